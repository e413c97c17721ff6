//! `declare_axes!`: the one declaration of the matrix's axes ([`super::axes`] invokes it once).
//!
//! From one row per axis, in table order, it generates the [`Axis`](super::Axis) enum, the axis
//! fields of [`Block`](super::Block), [`Where`](super::Where) and
//! [`RunConfig`](super::RunConfig) (serde fields in row order: the spec's fingerprint and
//! runs.jsonl depend on that order, so the row order is the serde order by construction), the
//! table `AXES` (every row's `block`, `filter`, `get` and `set` read or write the axis's field)
//! and [`Axis::ALL`](super::Axis::ALL).
//!
//! A row:
//!
//! ```text
//! /// Doc of the Axis variant.
//! Variant => field {
//!     group: Other | Real | Practical,
//!     sample: "TOML text of a value unlike its nominal one",
//!     value: AxisValue variant of a run's value,
//!     list: List variant of a block's (and a `where`'s) list,
//!     #[serde(...)] lists: Option<...>,    // the Block and Where field's type and serde attributes
//!     /// Doc of the Block field.
//!     block,
//!     /// Doc of the Where field.
//!     filter,
//!     /// Doc of the RunConfig field.
//!     #[serde(...)] run: Type,             // the RunConfig field's type and serde attributes
//!     nominal: |n: &Nominal| -> AxisValue, // the value of a run whose block does not list it
//!     domain: fn(f64) -> Option<&'static str>,
//!     apply: |s: &mut Scenario, c: &RunConfig| -> Result<(), ScenarioError>,
//! }
//! ```

/// Declares the axes: see the module doc.
macro_rules! declare_axes {
    ($(
        $(#[$adoc:meta])*
        $variant:ident => $field:ident {
            group: $group:ident,
            sample: $sample:literal,
            value: $value:ident,
            list: $list:ident,
            $(#[$lattr:meta])* lists: $lty:ty,
            $(#[$bdoc:meta])* block,
            $(#[$wdoc:meta])* filter,
            $(#[$rattr:meta])* run: $rty:ty,
            nominal: $nominal:expr,
            domain: $domain:expr,
            apply: $apply:expr $(,)?
        }
    ),+ $(,)?) => {
        /// An axis of the matrix. Its [`name`](Axis::name) is the spec's field name, the key's
        /// `axis=` prefix and the column name of summary.csv.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[non_exhaustive]
        pub enum Axis {
            $($(#[$adoc])* $variant,)+
        }

        /// The number of axes.
        const AXIS_COUNT: usize = [$(Axis::$variant),+].len();

        impl Axis {
            /// Every axis, in expansion order (the last varies fastest).
            pub const ALL: [Axis; AXIS_COUNT] = [$(Axis::$variant),+];
        }

        /// One block: a full factorial over the axes it lists.
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct Block {
            /// Block name (unique, used in outputs and criteria).
            pub name: String,
            $($(#[$bdoc])* $(#[$lattr])* pub $field: $lty,)+
        }

        /// Restricts a criterion to runs whose axis values are in the given lists.
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct Where {
            $($(#[$wdoc])* $(#[$lattr])* pub $field: $lty,)+
        }

        /// One run's configuration (one value per axis). The default is no run of the matrix
        /// (every value zero, empty or the base scenario's own); the matrix sets every axis.
        #[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct RunConfig {
            $($(#[$rattr])* pub $field: $rty,)+
        }

        /// The table of the axes, in expansion order (the last varies fastest); row i is axis i
        /// of [`Axis::ALL`].
        pub(crate) const AXES: [AxisDef; AXIS_COUNT] = [$(
            AxisDef {
                axis: Axis::$variant,
                name: stringify!($field),
                group: Group::$group,
                sample: $sample,
                block: |b| b.$field.as_ref().map(|v| List::$list(v)),
                filter: |w| w.$field.as_ref().map(|v| List::$list(v)),
                nominal: $nominal,
                get: |c| AxisValue::$value(Clone::clone(&c.$field)),
                set: |c, v| {
                    if let AxisValue::$value(x) = v {
                        c.$field = x;
                    }
                },
                domain: $domain,
                apply: $apply,
            },
        )+];
    };
}
