//! The run list: each block's full factorial over the axis table (the last axis, `seed`, varying
//! fastest), configurations normalized and de-duplicated by key, ids in list order; the run
//! count bound, a block's values and varied axes, `where` filters, the spec's fingerprint.

use super::axes::{AXES, List};
use super::{Axis, AxisValue, Block, PlannedRun, SeedAxis, Spec, Where, canonical_coalitions};
use std::collections::{BTreeSet, HashMap};

impl List<'_> {
    /// The number of values.
    fn len(&self) -> u128 {
        match *self {
            List::Controllers(v) => v.len() as u128,
            List::Names(v) => v.len() as u128,
            List::Drones(v) | List::Delays(v) => v.len() as u128,
            List::Coalitions(v) => v.len() as u128,
            List::Adaptations(v) => v.len() as u128,
            List::Schedules(v) => v.len() as u128,
            List::Reals(v) | List::OptReals(v) => v.len() as u128,
            List::Executions(v) => v.len() as u128,
            List::Stations(v) => v.len() as u128,
            List::Estimators(v) => v.len() as u128,
            List::Turbulences(v) => v.len() as u128,
            List::Saturations(v) => v.len() as u128,
            List::Seeds(s) => s.len(),
        }
    }

    /// The values a run of a block listing this can have (coalitions in canonical form).
    fn values(&self) -> Vec<AxisValue> {
        fn each<T: Copy>(v: &[T], f: impl Fn(T) -> AxisValue) -> Vec<AxisValue> {
            v.iter().map(|x| f(*x)).collect()
        }
        match *self {
            List::Controllers(v) => each(v, AxisValue::Controller),
            List::Names(v) => v.iter().cloned().map(AxisValue::Name).collect(),
            List::Drones(v) => each(v, |n| AxisValue::Drones(Some(n))),
            List::Coalitions(v) => v
                .iter()
                .map(|s| AxisValue::Coalitions(canonical_coalitions(s)))
                .collect(),
            List::Adaptations(v) => each(v, |a| AxisValue::Adaptation(Some(a))),
            List::Schedules(v) => each(v, |k| AxisValue::Schedule(Some(k))),
            List::Reals(v) => each(v, AxisValue::Real),
            List::Executions(v) => each(v, |e| AxisValue::Execution(Some(e))),
            List::Stations(v) => each(v, |s| AxisValue::Station(Some(s))),
            List::Delays(v) => each(v, |d| AxisValue::Delay(Some(d))),
            List::OptReals(v) => each(v, |x| AxisValue::OptReal(Some(x))),
            List::Estimators(v) => each(v, |e| AxisValue::Estimator(Some(e))),
            List::Turbulences(v) => each(v, |t| AxisValue::Turbulence(Some(t))),
            List::Saturations(v) => each(v, |x| AxisValue::Saturation(Some(x))),
            List::Seeds(s) => s.values().into_iter().map(AxisValue::Seed).collect(),
        }
    }

    /// True when a criterion's list selects a run's value: a run at the base scenario's own value
    /// (None) has none to match, and coalitions compare in canonical form.
    fn selects(&self, v: &AxisValue) -> bool {
        fn some<T: PartialEq>(l: &[T], v: &Option<T>) -> bool {
            v.as_ref().is_some_and(|v| l.contains(v))
        }
        match (*self, v) {
            (List::Controllers(l), AxisValue::Controller(c)) => l.contains(c),
            (List::Names(l), AxisValue::Name(s)) => l.contains(s),
            (List::Drones(l), AxisValue::Drones(n)) => some(l, n),
            (List::Coalitions(l), AxisValue::Coalitions(c)) => {
                l.iter().any(|s| canonical_coalitions(s) == *c)
            }
            (List::Adaptations(l), AxisValue::Adaptation(a)) => some(l, a),
            (List::Schedules(l), AxisValue::Schedule(k)) => some(l, k),
            (List::Reals(l), AxisValue::Real(x)) => l.contains(x),
            (List::Executions(l), AxisValue::Execution(e)) => some(l, e),
            (List::Stations(l), AxisValue::Station(s)) => some(l, s),
            (List::Delays(l), AxisValue::Delay(d)) => some(l, d),
            (List::OptReals(l), AxisValue::OptReal(x)) => some(l, x),
            (List::Estimators(l), AxisValue::Estimator(e)) => some(l, e),
            (List::Turbulences(l), AxisValue::Turbulence(t)) => some(l, t),
            (List::Saturations(l), AxisValue::Saturation(x)) => some(l, x),
            (List::Seeds(SeedAxis::List(l)), AxisValue::Seed(s)) => l.contains(s),
            (List::Seeds(SeedAxis::Range { from, to }), AxisValue::Seed(s)) => {
                (*from..=*to).contains(s)
            }
            // A value of another axis's type: the table never pairs them.
            _ => false,
        }
    }
}

impl Spec {
    /// An upper bound of the run count ([`Spec::expand`] removes duplicates): the sum over the
    /// blocks of the product of their axis sizes. None when it overflows `u128`. A validated spec
    /// has a bound of at most [`MAX_RUNS`](crate::limits::MAX_RUNS).
    pub fn run_bound(&self) -> Option<u128> {
        self.blocks
            .iter()
            .try_fold(0u128, |t, b| t.checked_add(Self::block_size(b)?))
    }

    /// Every axis's values in block `b`, in [`Axis::ALL`] order: its list, or the nominal value
    /// when it does not list the axis.
    fn lists(&self, b: &Block) -> Vec<Vec<AxisValue>> {
        AXES.iter()
            .map(|d| match (d.block)(b) {
                Some(list) => list.values(),
                None => vec![(d.nominal)(&self.nominal)],
            })
            .collect()
    }

    /// The product of a block's axis sizes, in [`Axis::ALL`] order (None when it overflows
    /// `u128`).
    pub(super) fn block_size(b: &Block) -> Option<u128> {
        AXES.iter()
            .map(|d| (d.block)(b).map_or(1, |l| l.len()))
            .try_fold(1u128, u128::checked_mul)
    }

    /// The axes a block varies (lists more than one value for), in [`Axis::ALL`] order.
    pub fn varied_axes(&self, block: &str) -> Vec<Axis> {
        let Some(b) = self.blocks.iter().find(|b| b.name == block) else {
            return Vec::new();
        };
        Axis::ALL
            .into_iter()
            .zip(self.lists(b))
            .filter(|(_, l)| l.len() > 1)
            .map(|(a, _)| a)
            .collect()
    }

    /// True when some block lists axis `axis` ([`Block::lists`]).
    pub fn lists_axis(&self, axis: Axis) -> bool {
        self.blocks.iter().any(|b| b.lists(axis))
    }

    /// The values block `block` lists for `axis` (the nominal value when it does not list it).
    pub fn block_values(&self, block: &str, axis: Axis) -> Vec<AxisValue> {
        let Some(b) = self.blocks.iter().find(|b| b.name == block) else {
            return Vec::new();
        };
        let d = axis.def();
        match (d.block)(b) {
            Some(list) => list.values(),
            None => vec![(d.nominal)(&self.nominal)],
        }
    }

    /// The full, ordered, de-duplicated run list (module docs). Each configuration is
    /// [normalized](super::RunConfig::normalize) before it is looked up, so an LQR run listed with
    /// several coalition structures is one run.
    pub fn expand(&self) -> Vec<PlannedRun> {
        let mut runs: Vec<PlannedRun> = Vec::new();
        let mut index: HashMap<String, usize> = HashMap::new();
        let template = self.nominal_config();
        for b in &self.blocks {
            let lists = self.lists(b);
            // One digit per axis in Axis::ALL order; the last (seed) turns fastest.
            if lists.iter().any(Vec::is_empty) {
                continue;
            }
            let mut at = [0usize; Axis::ALL.len()];
            'block: loop {
                let mut config = template.clone();
                for ((d, list), &i) in AXES.iter().zip(&lists).zip(&at) {
                    if let Some(v) = list.get(i) {
                        (d.set)(&mut config, v.clone());
                    }
                }
                config.normalize();
                let key = config.key();
                match index.get(&key) {
                    Some(&i) => {
                        if !runs[i].blocks.contains(&b.name) {
                            runs[i].blocks.push(b.name.clone());
                        }
                    }
                    None => {
                        index.insert(key.clone(), runs.len());
                        runs.push(PlannedRun {
                            id: runs.len(),
                            key,
                            blocks: vec![b.name.clone()],
                            config,
                        });
                    }
                }
                // The next combination: the last digit that can still turn turns, those after it
                // start over.
                let mut k = lists.len();
                loop {
                    if k == 0 {
                        break 'block;
                    }
                    k -= 1;
                    at[k] += 1;
                    if at[k] < lists[k].len() {
                        break;
                    }
                    at[k] = 0;
                }
            }
        }
        runs
    }

    /// The scenario names the spec uses anywhere.
    pub fn used_scenarios(&self) -> BTreeSet<String> {
        let mut s = BTreeSet::new();
        s.insert(self.nominal.scenario.clone());
        for b in &self.blocks {
            for n in b.scenario.iter().flatten() {
                s.insert(n.clone());
            }
        }
        s
    }

    /// A stable 64-bit fingerprint of the spec (FNV-1a of its canonical JSON), written to every
    /// shard's manifest so that merging shards of different specs fails.
    pub fn fingerprint(&self) -> String {
        let json = serde_json::to_string(self).unwrap_or_default();
        format!("{:016x}", fnv1a(json.as_bytes()))
    }
}

/// FNV-1a, 64 bit.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

impl Where {
    /// True when `c` satisfies every listed axis restriction.
    pub fn matches(&self, c: &super::RunConfig) -> bool {
        AXES.iter().all(|d| match (d.filter)(self) {
            Some(list) => list.selects(&(d.get)(c)),
            None => true,
        })
    }
}
