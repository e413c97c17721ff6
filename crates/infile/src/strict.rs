//! Fixed-length arrays that refuse a longer input as they refuse a shorter one.
//!
//! serde's own `[T; N]` stops reading after N elements and leaves the rest to the format:
//! the `toml` crate drops the extra entries without a word, so `position_m = [0, 1, 2, 3]`
//! would load as `[0, 1, 2]`. [`Strict`] reads the whole array and fails with serde's
//! `invalid length L, expected an array of length N` for every L != N, which the formats
//! report with the field's path and line, as they do for a short array.
//!
//! Use it on a field with `#[serde(deserialize_with = "rollnash_infile::strict::array")]`
//! (`[T; N]`), `strict::matrix` (`[[T; C]; R]`, every row checked too) or `strict::vec_of_arrays`
//! (`Vec<[T; N]>`).

use serde::de::{self, Deserialize, Deserializer, IgnoredAny, SeqAccess, Visitor};
use std::fmt;
use std::marker::PhantomData;

/// `[T; N]` read strictly: exactly N elements, else serde's `invalid_length` error with the
/// number the input holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Strict<T, const N: usize>(pub [T; N]);

impl<'de, T: Deserialize<'de>, const N: usize> Deserialize<'de> for Strict<T, N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T, const N: usize>(PhantomData<T>);
        impl<'de, T: Deserialize<'de>, const N: usize> Visitor<'de> for V<T, N> {
            type Value = Strict<T, N>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "an array of length {N}")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut items = Vec::with_capacity(N);
                while let Some(e) = seq.next_element::<T>()? {
                    if items.len() == N {
                        // Count the rest (the input is bounded by the reader's limit) so the
                        // message gives the length the user wrote.
                        let mut len = N + 1;
                        while seq.next_element::<IgnoredAny>()?.is_some() {
                            len += 1;
                        }
                        return Err(de::Error::invalid_length(len, &self));
                    }
                    items.push(e);
                }
                let len = items.len();
                <[T; N]>::try_from(items)
                    .map(Strict)
                    .map_err(|_| de::Error::invalid_length(len, &self))
            }
        }
        d.deserialize_seq(V(PhantomData))
    }
}

/// `deserialize_with` for a `[T; N]` field.
pub fn array<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    Strict::<T, N>::deserialize(d).map(|s| s.0)
}

/// `deserialize_with` for a `[[T; C]; R]` field: R rows, each of exactly C entries.
pub fn matrix<'de, D, T, const R: usize, const C: usize>(d: D) -> Result<[[T; C]; R], D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    Strict::<Strict<T, C>, R>::deserialize(d).map(|s| s.0.map(|row| row.0))
}

/// `deserialize_with` for an `Option<[T; N]>` field (with `#[serde(default)]` for absence).
pub fn option_array<'de, D, T, const N: usize>(d: D) -> Result<Option<[T; N]>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    Option::<Strict<T, N>>::deserialize(d).map(|s| s.map(|s| s.0))
}

/// `deserialize_with` for a `Vec<[T; N]>` field: every element of exactly N entries.
pub fn vec_of_arrays<'de, D, T, const N: usize>(d: D) -> Result<Vec<[T; N]>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    Vec::<Strict<T, N>>::deserialize(d).map(|v| v.into_iter().map(|s| s.0).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    struct Doc {
        #[serde(deserialize_with = "array")]
        position: [f64; 3],
        #[serde(default, deserialize_with = "matrix")]
        inertia: [[f64; 3]; 3],
    }

    fn toml_err(text: &str) -> String {
        toml::from_str::<Doc>(text).unwrap_err().to_string()
    }

    #[test]
    fn exact_length_reads() {
        let d: Doc =
            toml::from_str("position = [1, 2, 3]\ninertia = [[1,0,0],[0,2,0],[0,0,3]]").unwrap();
        assert_eq!(d.position, [1.0, 2.0, 3.0]);
        assert_eq!(d.inertia[2], [0.0, 0.0, 3.0]);
    }

    #[test]
    fn longer_and_shorter_arrays_are_refused_with_their_length() {
        let e = toml_err("position = [1, 2, 3, 4]");
        assert!(
            e.contains("invalid length 4, expected an array of length 3"),
            "{e}"
        );
        assert!(e.contains("position"), "{e}");
        let e = toml_err("position = [1, 2]");
        assert!(
            e.contains("invalid length 2, expected an array of length 3"),
            "{e}"
        );
        let e = toml_err("position = [1, 2, 3]\ninertia = [[1,0,0,9],[0,2,0],[0,0,3]]");
        assert!(
            e.contains("invalid length 4, expected an array of length 3"),
            "{e}"
        );
        let e = toml_err("position = [1, 2, 3]\ninertia = [[1,0,0],[0,2,0],[0,0,3],[0,0,0]]");
        assert!(e.contains("invalid length 4"), "{e}");
        let e = serde_json::from_str::<Doc>(r#"{"position": [1, 2, 3, 4, 5]}"#)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("invalid length 5, expected an array of length 3"),
            "{e}"
        );
    }
}
