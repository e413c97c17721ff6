//! The JSON (serde) form of a game, and the reading of a game file; the schema is documented in
//! `docs/dgame.md`. Output forms of solutions are the CLI's (`rollnash_viz::game_json`).
//!
//! Matrices are arrays of rows. A time-invariant game reads
//! `{"horizon": N, "A": A, "B": [B_1, ...], "Q": [Q_1, ...], "S": [S_1, ...],
//!   "R": [[R_11, R_12, ...], ...], "x0": [...], "c": [...], "r": [r_1, ...]}`
//! with `null` allowed for R_ij (i != j), for `c` and for each r_i. Time-varying extension: any of
//! A, B_i, Q_i, R_ij, c may instead be an object `{"stages": [value_0, ..., value_{N-1}]}`, and a
//! reference r_i may be one vector (constant) or `{"stages": [r_i[0], ..., r_i[N]]}` (N+1 vectors).
//!
//! This module converts to and from [`GameSpec`]; reading and writing text is the caller's
//! (e.g. with `serde_json`).

use faer::{Col, Mat, MatRef};
use serde::{Deserialize, Serialize};

use crate::error::{BuildError, MatrixKind, MatrixName};
use crate::game::{Game, GameSpec, StageData};

/// A matrix as an array of rows.
pub type Rows = Vec<Vec<f64>>;

/// A value that is either the same at every stage or listed per stage (`{"stages": [...]}`).
///
/// Read by the shape of the JSON value (an array, or an object with `stages`), not by serde's
/// `untagged` trial, so that an error inside names its element (`A[0][0]: invalid type: string
/// "NaN", expected f64`) instead of "did not match any variant".
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(untagged)]
#[non_exhaustive]
pub enum StageJson<T> {
    /// The same at every stage.
    Invariant(T),
    /// Per stage.
    Varying {
        /// `stages[k]` is the value at stage k.
        stages: Vec<T>,
    },
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for StageJson<T> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{self, MapAccess, SeqAccess, Visitor};
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = StageJson<T>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "an array (the same at every stage) or {\"stages\": [...]} (one per stage)",
                )
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
                T::deserialize(de::value::SeqAccessDeserializer::new(seq)).map(StageJson::Invariant)
            }
            fn visit_map<M: MapAccess<'de>>(self, mut map: M) -> Result<Self::Value, M::Error> {
                let mut stages = None;
                while let Some(key) = map.next_key::<String>()? {
                    if key != "stages" {
                        return Err(de::Error::unknown_field(&key, &["stages"]));
                    }
                    if stages.is_some() {
                        return Err(de::Error::duplicate_field("stages"));
                    }
                    stages = Some(map.next_value::<Vec<T>>()?);
                }
                let stages = stages.ok_or_else(|| de::Error::missing_field("stages"))?;
                Ok(StageJson::Varying { stages })
            }
        }
        d.deserialize_any(V(std::marker::PhantomData))
    }
}

/// The JSON form of a game (plus an optional initial state). Unknown keys are rejected (a
/// misspelled `"r"` or `"c"` would otherwise silently drop the references or the drift); free text
/// goes in `"_comment"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GameFile {
    /// Free text, ignored by the solver.
    #[serde(rename = "_comment", default, skip_serializing_if = "Option::is_none")]
    pub comment: Option<String>,
    /// Horizon N.
    pub horizon: usize,
    /// A or A\[k\].
    #[serde(rename = "A")]
    pub a: StageJson<Rows>,
    /// B_i, one per player.
    #[serde(rename = "B")]
    pub b: Vec<StageJson<Rows>>,
    /// Q_i, one per player.
    #[serde(rename = "Q")]
    pub q: Vec<StageJson<Rows>>,
    /// S_i, one per player.
    #[serde(rename = "S")]
    pub s: Vec<Rows>,
    /// R_ij table; `null` off the diagonal means zero.
    #[serde(rename = "R")]
    pub r: Vec<Vec<Option<StageJson<Rows>>>>,
    /// Optional drift c.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c: Option<StageJson<Vec<f64>>>,
    /// Optional references r_i (`null` for players without one); JSON key `"r"`.
    #[serde(rename = "r", default, skip_serializing_if = "Option::is_none")]
    pub r_ref: Option<Vec<Option<StageJson<Vec<f64>>>>>,
    /// Optional initial state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x0: Option<Vec<f64>>,
}

fn to_mat(name: MatrixName, rows: &Rows) -> Result<Mat<f64>, BuildError> {
    let nr = rows.len();
    let nc = rows.first().map_or(0, Vec::len);
    for (i, row) in rows.iter().enumerate() {
        if row.len() != nc {
            return Err(BuildError::Ragged {
                matrix: name,
                row: i,
                len: row.len(),
                expected: nc,
            });
        }
    }
    Ok(Mat::from_fn(nr, nc, |i, j| rows[i][j]))
}

/// Rows of a matrix.
pub fn rows(m: MatRef<'_, f64>) -> Rows {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

fn col_vec(c: faer::ColRef<'_, f64>) -> Vec<f64> {
    (0..c.nrows()).map(|i| c[i]).collect()
}

fn stage_mat(name: MatrixName, s: &StageJson<Rows>) -> Result<StageData<Mat<f64>>, BuildError> {
    Ok(match s {
        StageJson::Invariant(m) => StageData::Invariant(to_mat(name, m)?),
        StageJson::Varying { stages } => StageData::Varying(
            stages
                .iter()
                .enumerate()
                .map(|(k, m)| to_mat(name.stage(k), m))
                .collect::<Result<_, _>>()?,
        ),
    })
}

fn stage_col(s: &StageJson<Vec<f64>>) -> StageData<Col<f64>> {
    let col = |v: &Vec<f64>| Col::from_fn(v.len(), |i| v[i]);
    match s {
        StageJson::Invariant(v) => StageData::Invariant(col(v)),
        StageJson::Varying { stages } => StageData::Varying(stages.iter().map(col).collect()),
    }
}

fn json_mat(d: &StageData<Mat<f64>>) -> StageJson<Rows> {
    match d {
        StageData::Invariant(m) => StageJson::Invariant(rows(m.as_ref())),
        StageData::Varying(v) => StageJson::Varying {
            stages: v.iter().map(|m| rows(m.as_ref())).collect(),
        },
    }
}

fn json_col(d: &StageData<Col<f64>>) -> StageJson<Vec<f64>> {
    match d {
        StageData::Invariant(c) => StageJson::Invariant(col_vec(c.as_ref())),
        StageData::Varying(v) => StageJson::Varying {
            stages: v.iter().map(|c| col_vec(c.as_ref())).collect(),
        },
    }
}

impl GameFile {
    /// Converts to an unvalidated [`GameSpec`] (ragged rows and a horizon over
    /// [`crate::limits::MAX_HORIZON`] are reported here, every other check by [`Game::new`]).
    pub fn to_spec(&self) -> Result<GameSpec, BuildError> {
        // The horizon first (Game::new checks it again, with every other limit).
        crate::limits::check_horizon(self.horizon)?;
        let a = stage_mat(MatrixName::new(MatrixKind::A), &self.a)?;
        let b = self
            .b
            .iter()
            .enumerate()
            .map(|(i, b)| stage_mat(MatrixName::new(MatrixKind::B).player(i), b))
            .collect::<Result<_, _>>()?;
        let q = self
            .q
            .iter()
            .enumerate()
            .map(|(i, q)| stage_mat(MatrixName::new(MatrixKind::Q).player(i), q))
            .collect::<Result<_, _>>()?;
        let s = self
            .s
            .iter()
            .enumerate()
            .map(|(i, s)| to_mat(MatrixName::new(MatrixKind::S).player(i), s))
            .collect::<Result<_, _>>()?;
        let r = self
            .r
            .iter()
            .enumerate()
            .map(|(i, row)| {
                row.iter()
                    .enumerate()
                    .map(|(j, e)| {
                        e.as_ref()
                            .map(|e| stage_mat(MatrixName::new(MatrixKind::R).pair(i, j), e))
                            .transpose()
                    })
                    .collect::<Result<Vec<_>, _>>()
            })
            .collect::<Result<_, _>>()?;
        let c = self.c.as_ref().map(stage_col);
        let references = self
            .r_ref
            .as_ref()
            .map(|v| v.iter().map(|e| e.as_ref().map(stage_col)).collect())
            .unwrap_or_default();
        Ok(GameSpec {
            horizon: self.horizon,
            a,
            b,
            c,
            q,
            s,
            r,
            references,
        })
    }

    /// Validated game and the initial state (checked against n) if the file has one.
    pub fn to_game(&self) -> Result<(Game, Option<Vec<f64>>), BuildError> {
        let game = Game::new(self.to_spec()?)?;
        if let Some(x0) = &self.x0 {
            if x0.len() != game.state_dim() {
                return Err(BuildError::Length {
                    matrix: MatrixName::new(MatrixKind::X0),
                    expected: game.state_dim(),
                    found: x0.len(),
                });
            }
            if let Some(row) = x0.iter().position(|v| !v.is_finite()) {
                return Err(BuildError::NonFinite {
                    matrix: MatrixName::new(MatrixKind::X0),
                    row,
                    col: 0,
                });
            }
        }
        Ok((game, self.x0.clone()))
    }

    /// The JSON form of `game` (references, when present, per stage).
    pub fn from_game(game: &Game, x0: Option<&[f64]>) -> GameFile {
        let spec = game.to_spec();
        let has_refs = spec.references.iter().any(Option::is_some);
        GameFile {
            comment: None,
            horizon: spec.horizon,
            a: json_mat(&spec.a),
            b: spec.b.iter().map(json_mat).collect(),
            q: spec.q.iter().map(json_mat).collect(),
            s: spec.s.iter().map(|m| rows(m.as_ref())).collect(),
            r: spec
                .r
                .iter()
                .map(|row| row.iter().map(|e| e.as_ref().map(json_mat)).collect())
                .collect(),
            c: spec.c.as_ref().map(json_col),
            r_ref: has_refs.then(|| {
                spec.references
                    .iter()
                    .map(|e| e.as_ref().map(json_col))
                    .collect()
            }),
            x0: x0.map(<[f64]>::to_vec),
        }
    }
}

/// Largest game file [`read_game_text`] reads (bytes): a JSON text this long already parses into
/// gigabytes.
pub const MAX_GAME_FILE_BYTES: u64 = 256 << 20;

/// Why a game file's text could not be read ([`read_game_text`]).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReadError {
    /// The file could not be opened or read.
    #[error("reading {}", path.display())]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The IO error.
        #[source]
        source: std::io::Error,
    },
    /// The file is longer than [`MAX_GAME_FILE_BYTES`].
    #[error("{}: file too large (limit {limit} bytes, 256 MiB, for a game file)", path.display())]
    TooLarge {
        /// The file.
        path: std::path::PathBuf,
        /// [`MAX_GAME_FILE_BYTES`].
        limit: u64,
    },
    /// The file is not UTF-8 text.
    #[error("{} is not UTF-8 text", path.display())]
    NotUtf8 {
        /// The file.
        path: std::path::PathBuf,
        /// The decoding error.
        #[source]
        source: std::string::FromUtf8Error,
    },
}

/// A game file's text, refused above [`MAX_GAME_FILE_BYTES`] (an endless file such as /dev/zero
/// is read only up to the limit).
pub fn read_game_text(path: &std::path::Path) -> Result<String, ReadError> {
    use std::io::Read as _;
    let io = |source| ReadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(MAX_GAME_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_GAME_FILE_BYTES {
        return Err(ReadError::TooLarge {
            path: path.to_path_buf(),
            limit: MAX_GAME_FILE_BYTES,
        });
    }
    String::from_utf8(bytes).map_err(|source| ReadError::NotUtf8 {
        path: path.to_path_buf(),
        source,
    })
}
