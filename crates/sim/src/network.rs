//! Communication between the drones: what the `[communication]` table of a scenario does
//! (docs/robustness.md, "Execution").
//!
//! Every drone owns some states ([`crate::practical::state_owner`]). At each control sample k
//! every drone sends the states it owns (as measured, or as estimated) to every other receiver;
//! a receiver is a drone, or the ground station of a central controller. The packet sent at k
//! arrives at k + d, unless it is lost, which happens with probability p independently for each
//! (receiver, sender, sample). A receiver's view of a sender's states is the last packet that
//! arrived; before the first one arrives it is the sample-0 value (the drones exchange their start
//! states before take-off). A drone sees its own states at once.
//!
//! A central controller sends each drone its inputs over the same kind of link: the command
//! computed at k arrives at k + d unless lost (probability p); a drone applies the last command
//! that arrived, and its trim input before the first one. The station's own drone (drone 1 when
//! the station is `drone1`) applies its inputs at once.
//!
//! Randomness: the state packets draw from `ChaCha8Rng::seed_from_u64(seed)` on stream 0 and the
//! command packets on stream 1 (`set_stream`), one uniform in [0, 1) per packet in a fixed order
//! (sample by sample; receivers in order, drones then the ground station; senders in drone
//! order), drawn whether or not the packet could arrive yet, so that the losses do not depend on
//! the delay (a ground station's links take their draws in the same sequence, so adding one
//! changes the drones' draws; in a ground-station run the drones' views are not used). A packet
//! is lost when its uniform is below p, so p = 0 loses none and p = 1 loses all.

use crate::practical::{CommSpec, state_owner};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rollnash_model::FleetLayout;

/// The state links of one run: the view of every receiver (module docs). Allocation-free per
/// sample.
#[derive(Clone, Debug)]
pub struct Network {
    drones: usize,
    nx: usize,
    owner: Vec<usize>,
    delay: usize,
    loss: f64,
    rng: ChaCha8Rng,
    /// The last `delay + 1` sent vectors, ring buffer of nx each; slot `k % (delay + 1)`.
    history: Vec<f64>,
    /// Per receiver (drones, then the ground station), its view (nx each).
    views: Vec<f64>,
    /// Samples exchanged so far.
    k: usize,
}

impl Network {
    /// The links of a validated `spec` for `layout`'s drones; with `ground`, a ground station
    /// (receiver index N) that owns no state.
    pub fn new(spec: &CommSpec, layout: &FleetLayout, ground: bool) -> Self {
        let (drones, nx) = (layout.drones(), layout.nx());
        let receivers = drones + usize::from(ground);
        Self {
            drones,
            nx,
            owner: state_owner(layout),
            delay: spec.delay_samples,
            loss: spec.loss,
            rng: ChaCha8Rng::seed_from_u64(spec.seed),
            history: vec![0.0; (spec.delay_samples + 1) * nx],
            views: vec![0.0; receivers * nx],
            k: 0,
        }
    }

    /// Number of receivers (the drones, and the ground station when there is one).
    pub fn receivers(&self) -> usize {
        self.views.len() / self.nx.max(1)
    }

    /// True when the links neither delay nor lose anything (delay 0, loss 0): every receiver's
    /// view is then the sent vector itself at every sample.
    pub fn is_transparent(&self) -> bool {
        self.delay == 0 && self.loss == 0.0
    }

    /// Exchanges the sample-k vector `y` (what every drone knows of its own states; length nx):
    /// afterwards [`Network::view`] gives each receiver's information at sample k. The first call
    /// is sample 0 and sets every view to `y`.
    pub fn exchange(&mut self, y: &[f64]) {
        let (nx, d) = (self.nx, self.delay);
        if y.len() < nx {
            // A short vector is a caller's bug; nothing is exchanged rather than a panic.
            return;
        }
        let slot = self.k % (d + 1);
        self.history[slot * nx..(slot + 1) * nx].copy_from_slice(&y[..nx]);
        if self.k == 0 {
            for r in 0..self.receivers() {
                self.views[r * nx..(r + 1) * nx].copy_from_slice(&y[..nx]);
            }
        }
        // The packet arriving now was sent at k - d: the oldest slot of the ring.
        let sent = self.k.checked_sub(d);
        let old = sent.map(|s| s % (d + 1));
        for r in 0..self.receivers() {
            for s in 0..self.drones {
                if s == r {
                    continue;
                }
                let u: f64 = self.rng.random();
                if let Some(o) = old
                    && u >= self.loss
                {
                    for i in 0..nx {
                        if self.owner[i] == s {
                            self.views[r * nx + i] = self.history[o * nx + i];
                        }
                    }
                }
            }
            if r < self.drones {
                for i in 0..nx {
                    if self.owner[i] == r {
                        self.views[r * nx + i] = y[i];
                    }
                }
            }
        }
        self.k += 1;
    }

    /// Receiver r's information at the last exchanged sample (drones 0..N-1, then the ground
    /// station); empty for a receiver that does not exist.
    pub fn view(&self, r: usize) -> &[f64] {
        self.views
            .get(r * self.nx..(r + 1) * self.nx)
            .unwrap_or(&[])
    }
}

/// The command links of a central controller (module docs). Allocation-free per sample.
#[derive(Clone, Debug)]
pub struct CommandLink {
    delay: usize,
    loss: f64,
    /// The drone whose inputs need no link (the station's own), if any.
    local: Option<usize>,
    rng: ChaCha8Rng,
    /// The last `delay + 1` commands, ring buffer of nu each.
    history: Vec<f64>,
    /// What each drone applies (nu).
    held: Vec<f64>,
    nu: usize,
    k: usize,
}

impl CommandLink {
    /// The links of a validated `spec` for 4 inputs per drone of `layout`, the station's own
    /// drone `local` (0-based; None for a ground station) and the trim input `u_trim` every
    /// drone applies before its first command arrives.
    pub fn new(
        spec: &CommSpec,
        layout: &FleetLayout,
        local: Option<usize>,
        u_trim: &[f64],
    ) -> Self {
        let nu = layout.nu();
        let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
        rng.set_stream(1);
        let mut held = vec![0.0; nu];
        for (h, u) in held.iter_mut().zip(u_trim) {
            *h = *u;
        }
        Self {
            delay: spec.delay_samples,
            loss: spec.loss,
            local,
            rng,
            history: vec![0.0; (spec.delay_samples + 1) * nu],
            held,
            nu,
            k: 0,
        }
    }

    /// True when the command links neither delay nor lose anything: every drone applies the
    /// command sent at the same sample.
    pub fn is_transparent(&self) -> bool {
        self.delay == 0 && self.loss == 0.0
    }

    /// Sends the sample-k command `u` (length nu) and writes what every drone applies at k into
    /// `applied`.
    pub fn send(&mut self, u: &[f64], applied: &mut [f64]) {
        let (nu, d) = (self.nu, self.delay);
        if u.len() < nu || applied.len() < nu {
            // Short vectors are a caller's bug; nothing is sent rather than a panic.
            return;
        }
        let slot = self.k % (d + 1);
        self.history[slot * nu..(slot + 1) * nu].copy_from_slice(&u[..nu]);
        let old = self.k.checked_sub(d).map(|s| s % (d + 1));
        for drone in 0..nu / 4 {
            let rows = 4 * drone..4 * drone + 4;
            if Some(drone) == self.local {
                self.held[rows.clone()].copy_from_slice(&u[rows]);
                continue;
            }
            let draw: f64 = self.rng.random();
            if let Some(o) = old
                && draw >= self.loss
            {
                for r in rows {
                    self.held[r] = self.history[o * nu + r];
                }
            }
        }
        applied[..nu].copy_from_slice(&self.held);
        self.k += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(d: usize, p: f64) -> CommSpec {
        CommSpec {
            delay_samples: d,
            loss: p,
            seed: 3,
        }
    }

    /// A state that encodes its sample: y_k[i] = 1000 k + i.
    fn y(k: usize, nx: usize) -> Vec<f64> {
        (0..nx).map(|i| 1000.0 * k as f64 + i as f64).collect()
    }

    #[test]
    fn a_delay_without_loss_gives_the_d_sample_old_state() {
        let lay = FleetLayout::new(3);
        let owner = state_owner(&lay);
        for d in [0, 1, 2, 5] {
            let mut net = Network::new(&spec(d, 0.0), &lay, true);
            for k in 0..20 {
                net.exchange(&y(k, lay.nx()));
                for r in 0..4 {
                    let v = net.view(r);
                    for i in 0..lay.nx() {
                        let fresh = r < 3 && owner[i] == r;
                        let age = if fresh { 0 } else { d };
                        let expect = y(k.saturating_sub(age), lay.nx())[i];
                        assert_eq!(v[i], expect, "d = {d}, k = {k}, receiver {r}, state {i}");
                    }
                }
            }
        }
    }

    #[test]
    fn total_loss_holds_the_first_value_and_partial_loss_has_its_rate() {
        let lay = FleetLayout::new(2);
        let owner = state_owner(&lay);
        let mut net = Network::new(&spec(1, 1.0), &lay, false);
        for k in 0..10 {
            net.exchange(&y(k, lay.nx()));
            for r in 0..2 {
                for i in 0..lay.nx() {
                    let expect = if owner[i] == r {
                        y(k, lay.nx())[i]
                    } else {
                        y(0, lay.nx())[i]
                    };
                    assert_eq!(net.view(r)[i], expect);
                }
            }
        }
        // p = 0.3 with d = 0: drone 2's view of x1 is fresh in about 70 % of the samples.
        let mut net = Network::new(&spec(0, 0.3), &lay, false);
        let m = 20_000;
        let mut fresh = 0;
        for k in 0..m {
            let yk = y(k, lay.nx());
            net.exchange(&yk);
            if net.view(1)[0] == yk[0] {
                fresh += 1;
            }
        }
        // Binomial(20000, 0.7): standard error 0.0032; 0.02 is six of them.
        let rate = fresh as f64 / m as f64;
        assert!((rate - 0.7).abs() < 0.02, "arrival rate {rate}");
    }

    #[test]
    fn commands_travel_the_delay_and_start_from_the_trim() {
        let lay = FleetLayout::new(2);
        let trim = vec![7.0; 8];
        let mut link = CommandLink::new(&spec(2, 0.0), &lay, Some(0), &trim);
        let mut applied = vec![0.0; 8];
        for k in 0..6 {
            let u: Vec<f64> = (0..8).map(|r| 100.0 * k as f64 + r as f64).collect();
            link.send(&u, &mut applied);
            for r in 0..8 {
                let expect = if r < 4 {
                    u[r]
                } else if k < 2 {
                    7.0
                } else {
                    100.0 * (k - 2) as f64 + r as f64
                };
                assert_eq!(applied[r], expect, "k = {k}, input {r}");
            }
        }
        // The command stream is not the state stream: same seed, other draws.
        let mut a = ChaCha8Rng::seed_from_u64(3);
        let mut b = ChaCha8Rng::seed_from_u64(3);
        b.set_stream(1);
        assert_ne!(a.random::<f64>(), b.random::<f64>());
    }
}
