//! Shards of the run list: `K/N` holds every run whose id is K - 1 modulo N.

use serde::{Deserialize, Serialize};
use std::fmt;

/// A shard `K/N` (1 <= K <= N): run `id` belongs to it when `id mod N == K - 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// 1-based shard index K.
    pub k: usize,
    /// Number of shards N.
    pub n: usize,
}

/// Why a `--shard` value is not a shard `K/N`; every message quotes the text given.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ShardError {
    /// The text has no `/`.
    #[error("shard `{text}` must be K/N, e.g. 1/4")]
    Form {
        /// The text given.
        text: String,
    },
    /// K (before the `/`) is not a non-negative integer.
    #[error("shard `{text}`: K = `{k}` is not a positive integer")]
    K {
        /// The text given.
        text: String,
        /// Its K part.
        k: String,
    },
    /// N (after the `/`) is not a non-negative integer.
    #[error("shard `{text}`: N = `{n}` is not a positive integer")]
    N {
        /// The text given.
        text: String,
        /// Its N part.
        n: String,
    },
    /// K or N is 0, or K is more than N.
    #[error("shard `{text}`: need 1 <= K <= N")]
    Range {
        /// The text given.
        text: String,
    },
}

impl Shard {
    /// The whole run list.
    pub const ALL: Shard = Shard { k: 1, n: 1 };

    /// Parses `K/N`.
    ///
    /// # Errors
    /// [`ShardError`]: no `/`, a part that is not an integer, or not 1 <= K <= N.
    pub fn parse(s: &str) -> Result<Shard, ShardError> {
        let text = || s.to_string();
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| ShardError::Form { text: text() })?;
        let k_val: usize = k.trim().parse().map_err(|_| ShardError::K {
            text: text(),
            k: k.to_string(),
        })?;
        let n_val: usize = n.trim().parse().map_err(|_| ShardError::N {
            text: text(),
            n: n.to_string(),
        })?;
        if n_val == 0 || k_val == 0 || k_val > n_val {
            return Err(ShardError::Range { text: text() });
        }
        Ok(Shard { k: k_val, n: n_val })
    }

    /// True when run `id` belongs to this shard.
    pub fn contains(&self, id: usize) -> bool {
        id % self.n == self.k - 1
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl Shard {
    /// The runs of `all` that belong to this shard, in order.
    pub fn runs(&self, all: &[super::PlannedRun]) -> Vec<super::PlannedRun> {
        all.iter()
            .filter(|r| self.contains(r.id))
            .cloned()
            .collect()
    }
}
