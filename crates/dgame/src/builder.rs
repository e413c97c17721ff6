//! [`GameBuilder`] and [`Player`]: a game described field by field, with names instead of
//! positions (nothing to swap by mistake), then validated by [`Game::new`].

use faer::{Col, Mat};

use crate::error::BuildError;
use crate::game::{Game, GameSpec, StageData};

/// One player's data for a [`GameBuilder`]: input matrix B_i, weights Q_i, S_i, R_ii, optional
/// weights R_ij on the other players' inputs and an optional reference r_i.
///
/// Every `impl Into<StageData<_>>` argument takes a `Mat` (or `Col`) for data that is the same at
/// every stage, or a `Vec` of them for data given per stage (N entries; N+1 for a reference).
///
/// ```
/// use dgame::Player;
/// use dgame::faer::{Col, Mat};
/// let p = Player::new(Mat::<f64>::zeros(3, 1))
///     .state_weight(Mat::<f64>::identity(3, 3))
///     .terminal_weight(Mat::<f64>::identity(3, 3) * 10.0)
///     .input_weight(Mat::<f64>::identity(1, 1))
///     .reference(Col::<f64>::ones(3));
/// # let _ = p;
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct Player {
    b: StageData<Mat<f64>>,
    q: Option<StageData<Mat<f64>>>,
    s: Option<Mat<f64>>,
    r_own: Option<StageData<Mat<f64>>>,
    r_other: Vec<(usize, StageData<Mat<f64>>)>,
    reference: Option<StageData<Col<f64>>>,
}

impl Player {
    /// A player with input matrix B_i (n x m_i; m_i is this player's input size).
    pub fn new(input_matrix: impl Into<StageData<Mat<f64>>>) -> Self {
        Self {
            b: input_matrix.into(),
            q: None,
            s: None,
            r_own: None,
            r_other: Vec::new(),
            reference: None,
        }
    }
    /// Stage state weight Q_i\[k\] (n x n, symmetric). Required.
    pub fn state_weight(mut self, q: impl Into<StageData<Mat<f64>>>) -> Self {
        self.q = Some(q.into());
        self
    }
    /// Terminal state weight S_i (n x n, symmetric). Required.
    pub fn terminal_weight(mut self, s: Mat<f64>) -> Self {
        self.s = Some(s);
        self
    }
    /// Weight R_ii\[k\] on the player's own input (m_i x m_i, symmetric). Required.
    pub fn input_weight(mut self, r: impl Into<StageData<Mat<f64>>>) -> Self {
        self.r_own = Some(r.into());
        self
    }
    /// Weight R_ij\[k\] on player `other`'s input u_j (m_j x m_j, 0-based `other`; default zero).
    /// It changes only this player's cost value, never the open-loop equilibrium. Setting
    /// `other` to the player itself is the same as [`Player::input_weight`].
    pub fn cross_weight(mut self, other: usize, r: impl Into<StageData<Mat<f64>>>) -> Self {
        self.r_other.retain(|(j, _)| *j != other);
        self.r_other.push((other, r.into()));
        self
    }
    /// Reference r_i\[k\] (length n): one `Col` for a constant reference, or N+1 of them
    /// (k = 0..N). Default: none (the player regulates to zero). A receding-horizon controller
    /// that overwrites the references at every step ([`crate::Solver::reference_mut`]) can start
    /// from `Col::zeros(n)`.
    pub fn reference(mut self, r: impl Into<StageData<Col<f64>>>) -> Self {
        self.reference = Some(r.into());
        self
    }
}

/// Builds a [`Game`] from named fields: the horizon, the dynamics A (and optional drift c), then
/// one [`Player`] per player, in order (player 1 first). [`GameBuilder::build`] validates
/// everything ([`Game::new`]); errors name the player and the field (`Q_2 is 4 x 4, expected 3 x 3`,
/// `player 2: S_i is required (set it with Player::terminal_weight)`).
///
/// ```
/// use dgame::{Game, Player};
/// use dgame::faer::{Col, Mat};
/// let (n, h) = (2, 30);
/// let a = Mat::from_fn(n, n, |i, j| if i == j { 1.0 } else if j == i + 1 { 0.1 } else { 0.0 });
/// let b = Mat::from_fn(n, 1, |i, _| if i == 1 { 0.1 } else { 0.0 });
/// let q = Mat::<f64>::identity(n, n);
/// let game = Game::builder(h)
///     .dynamics(a)
///     .drift(Col::from_fn(n, |i| 0.01 * i as f64))
///     .player(
///         Player::new(b.clone())
///             .state_weight(q.clone())
///             .terminal_weight(q.clone())
///             .input_weight(Mat::from_fn(1, 1, |_, _| 0.1))
///             .cross_weight(1, Mat::from_fn(1, 1, |_, _| 0.05))
///             .reference(Col::from_fn(n, |i| if i == 0 { 1.0 } else { 0.0 })),
///     )
///     .player(
///         Player::new(b)
///             .state_weight(q.clone() * 2.0)
///             .terminal_weight(q)
///             .input_weight(Mat::from_fn(1, 1, |_, _| 0.2)),
///     )
///     .build()?;
/// assert_eq!((game.players(), game.state_dim(), game.horizon()), (2, 2, 30));
/// assert!(game.has_reference(0) && !game.has_reference(1) && game.has_drift());
///
/// // A missing weight is named with its player.
/// let e = Game::builder(h)
///     .dynamics(Mat::<f64>::identity(n, n))
///     .player(Player::new(Mat::<f64>::zeros(n, 1)).state_weight(Mat::<f64>::identity(n, n)))
///     .build()
///     .unwrap_err();
/// assert_eq!(e.to_string(), "player 1: S_i is required (set it with Player::terminal_weight)");
/// # Ok::<(), dgame::DgameError>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct GameBuilder {
    horizon: usize,
    a: Option<StageData<Mat<f64>>>,
    c: Option<StageData<Col<f64>>>,
    players: Vec<Player>,
}

impl Game {
    /// A [`GameBuilder`] for horizon N = `horizon`.
    pub fn builder(horizon: usize) -> GameBuilder {
        GameBuilder {
            horizon,
            a: None,
            c: None,
            players: Vec::new(),
        }
    }
}

impl GameBuilder {
    /// State transition A\[k\] (n x n; n is the game's state size). Required.
    pub fn dynamics(mut self, a: impl Into<StageData<Mat<f64>>>) -> Self {
        self.a = Some(a.into());
        self
    }
    /// Drift c\[k\] (length n): one `Col`, or N of them. Default: none.
    pub fn drift(mut self, c: impl Into<StageData<Col<f64>>>) -> Self {
        self.c = Some(c.into());
        self
    }
    /// Adds the next player (the first call is player 1, 0-based index 0).
    pub fn player(mut self, p: Player) -> Self {
        self.players.push(p);
        self
    }

    /// The unvalidated [`GameSpec`] (for JSON or further edits); fails with
    /// [`BuildError::MissingData`] when A or a player's Q_i, S_i or R_ii is missing, and with
    /// [`BuildError::PlayerIndex`] for a cross weight on a player that does not exist.
    pub fn into_spec(self) -> Result<GameSpec, BuildError> {
        let a = self.a.ok_or(BuildError::MissingData {
            player: None,
            field: "A",
            method: "GameBuilder::dynamics",
        })?;
        let np = self.players.len();
        let (mut b, mut q, mut s, mut r, mut references) = (
            Vec::with_capacity(np),
            Vec::with_capacity(np),
            Vec::with_capacity(np),
            Vec::with_capacity(np),
            Vec::with_capacity(np),
        );
        for (i, p) in self.players.into_iter().enumerate() {
            let missing = |field, method| BuildError::MissingData {
                player: Some(i),
                field,
                method,
            };
            q.push(p.q.ok_or(missing("Q_i", "Player::state_weight"))?);
            s.push(p.s.ok_or(missing("S_i", "Player::terminal_weight"))?);
            let mut row: Vec<Option<StageData<Mat<f64>>>> = vec![None; np];
            row[i] = p.r_own;
            for (j, rij) in p.r_other {
                let slot = row.get_mut(j).ok_or(BuildError::PlayerIndex {
                    player: j,
                    players: np,
                })?;
                *slot = Some(rij);
            }
            if row[i].is_none() {
                return Err(missing("R_ii", "Player::input_weight"));
            }
            b.push(p.b);
            r.push(row);
            references.push(p.reference);
        }
        // No references at all is stored as an empty list, as GameSpec documents.
        if references.iter().all(Option::is_none) {
            references.clear();
        }
        Ok(GameSpec {
            horizon: self.horizon,
            a,
            b,
            c: self.c,
            q,
            s,
            r,
            references,
        })
    }

    /// The validated game ([`GameBuilder::into_spec`], then [`Game::new`]).
    pub fn build(self) -> Result<Game, BuildError> {
        Game::new(self.into_spec()?)
    }
}
