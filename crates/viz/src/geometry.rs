//! The drawing geometry: a drone's X frame tilted by its attitude, and the two projections of the
//! animation (a 3-D perspective camera and the top view).
//!
//! Rotation: the conventions' ZYX Euler angles (docs/conventions.md, section 3), body to ground
//! `R = Rz(psi) Ry(theta) Rx(phi)`, the rotation whose third column is the thrust direction that
//! `rollnash_model` computes (`attitude` in crates/model/src/model.rs, field `thrust_dir`). The model
//! treats each drone as a rigid body without arms; the arms drawn here are the usual X
//! configuration, four arms in the body x-y plane at 45, 135, 225 and 315 deg from the body x axis
//! (the axis of the pitch theta), of a length chosen for the picture ([`ARM_M`]).

/// A point or vector of the ground frame (m): x, y, z (z up).
pub type P3 = [f64; 3];

/// The drawn arm length (m, centre to rotor): 0.25 m, about a 450 mm-class quadrotor (the paper's
/// drones weigh 1 kg), so that the frame is visible beside the 1 m cables.
pub const ARM_M: f64 = 0.25;

/// Body-to-ground rotation `R = Rz(psi) Ry(theta) Rx(phi)` of attitude `[phi, theta, psi]` (rad),
/// stored by rows: `R[i][k]`, ground axis i, body axis k.
pub fn rotation(eta: [f64; 3]) -> [[f64; 3]; 3] {
    let (sf, cf) = eta[0].sin_cos();
    let (st, ct) = eta[1].sin_cos();
    let (sp, cp) = eta[2].sin_cos();
    [
        [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
        [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
        [-st, ct * sf, ct * cf],
    ]
}

/// `m v` for a 3x3 matrix stored by rows.
pub fn mat_vec(m: &[[f64; 3]; 3], v: P3) -> P3 {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}

/// The four rotor positions (ground frame) of a drone at `center` with attitude `eta`:
/// `center + R(eta) arm [cos a, sin a, 0]` for a = 45, 135, 225, 315 deg.
pub fn x_frame(center: P3, eta: [f64; 3], arm: f64) -> [P3; 4] {
    let r = rotation(eta);
    let h = arm * std::f64::consts::FRAC_1_SQRT_2;
    let body = [[h, h, 0.0], [-h, h, 0.0], [-h, -h, 0.0], [h, -h, 0.0]];
    body.map(|b| {
        let g = mat_vec(&r, b);
        [center[0] + g[0], center[1] + g[1], center[2] + g[2]]
    })
}

fn sub(a: P3, b: P3) -> P3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: P3, b: P3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: P3, b: P3) -> P3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn unit(a: P3) -> P3 {
    let n = dot(a, a).sqrt();
    if n > 0.0 { a.map(|c| c / n) } else { a }
}

/// A pinhole camera: screen `(cx + f x_c / d, cy - f y_c / d)` for the point's camera coordinates
/// (x_c right, y_c up, d the depth along the viewing direction), pixels with y down.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    eye: P3,
    right: P3,
    up: P3,
    forward: P3,
    /// Focal length (px).
    pub focal: f64,
    /// Screen position of the optical axis (px).
    pub center: (f64, f64),
}

impl Camera {
    /// A camera at `distance` from `target`, seen from azimuth `azimuth` (rad, from the ground x
    /// axis towards y) and elevation `elevation` (rad, above the horizon, |elevation| < 90 deg so
    /// that the ground z axis points up on the screen).
    pub fn looking_at(
        target: P3,
        azimuth: f64,
        elevation: f64,
        distance: f64,
        focal: f64,
        center: (f64, f64),
    ) -> Self {
        let (sa, ca) = azimuth.sin_cos();
        let (se, ce) = elevation.sin_cos();
        let eye = [
            target[0] + distance * ce * ca,
            target[1] + distance * ce * sa,
            target[2] + distance * se,
        ];
        let forward = unit(sub(target, eye));
        let right = unit(cross(forward, [0.0, 0.0, 1.0]));
        let up = cross(right, forward);
        Self {
            eye,
            right,
            up,
            forward,
            focal,
            center,
        }
    }

    /// The screen position of `p`, or None behind (or at) the camera's plane or for a non-finite
    /// point.
    pub fn project(&self, p: P3) -> Option<(f64, f64)> {
        let c = sub(p, self.eye);
        let d = dot(c, self.forward);
        // A NaN depth fails `d > 1e-9` too.
        if d.partial_cmp(&1e-9) != Some(std::cmp::Ordering::Greater)
            || !p.iter().all(|v| v.is_finite())
        {
            return None;
        }
        Some((
            self.center.0 + self.focal * dot(c, self.right) / d,
            self.center.1 - self.focal * dot(c, self.up) / d,
        ))
    }
}

/// The top view: ground (x, y) to screen `(cx + s (x - x0), cy - s (y - y0))` (x right, y up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TopView {
    /// Pixels per metre.
    pub scale: f64,
    /// The ground point at the screen centre (m).
    pub origin: (f64, f64),
    /// The screen centre (px).
    pub center: (f64, f64),
}

impl TopView {
    /// The screen position of `p` (its z ignored), None for a non-finite point.
    pub fn project(&self, p: P3) -> Option<(f64, f64)> {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return None;
        }
        Some((
            self.center.0 + self.scale * (p[0] - self.origin.0),
            self.center.1 - self.scale * (p[1] - self.origin.1),
        ))
    }
}

/// What is drawn of a run at one sample: each drone's centre and rotors, each cable (payload to
/// drone) with its tension, and the payload.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// Drone j's centre of mass (ground frame, m).
    pub centers: Vec<P3>,
    /// Drone j's four rotor positions ([`x_frame`]).
    pub rotors: Vec<[P3; 4]>,
    /// The payload (m).
    pub payload: P3,
    /// Cable j's tension (N); a cable with T <= 0 (or a non-finite T) is drawn slack.
    pub tension: Vec<f64>,
}

impl Scene {
    /// The scene of drones at `centers` with attitudes `attitudes` and a payload at `payload`.
    pub fn new(centers: &[P3], attitudes: &[[f64; 3]], payload: P3, tension: &[f64]) -> Self {
        Self {
            centers: centers.to_vec(),
            rotors: centers
                .iter()
                .zip(attitudes)
                .map(|(&c, &a)| x_frame(c, a, ARM_M))
                .collect(),
            payload,
            tension: tension.to_vec(),
        }
    }

    /// True when cable j is slack (T_j <= 0, or not finite) at this sample.
    pub fn slack(&self, j: usize) -> bool {
        // A NaN tension counts as slack (`T > 0` is false).
        !self.tension.get(j).is_some_and(|t| *t > 0.0)
    }

    /// The segments drawn for the scene, in ground coordinates: per drone its two diagonals
    /// (rotor 1 to 3, rotor 2 to 4), then per drone its cable from the payload; each with
    /// `true` when it is a slack cable.
    pub fn segments(&self) -> Vec<(P3, P3, bool)> {
        let mut s = Vec::with_capacity(3 * self.centers.len());
        for r in &self.rotors {
            s.push((r[0], r[2], false));
            s.push((r[1], r[3], false));
        }
        for (j, &c) in self.centers.iter().enumerate() {
            s.push((self.payload, c, self.slack(j)));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    // Round-off of a handful of products of sines and cosines of O(1) numbers: a few ulps of 1.
    const TOL: f64 = 1e-12;

    fn close(a: P3, b: P3) {
        for k in 0..3 {
            assert_abs_diff_eq!(a[k], b[k], epsilon = TOL);
        }
    }

    #[test]
    fn rotation_third_column_is_the_models_thrust_direction() {
        // The formula of rollnash_model's attitude().thrust_dir (crates/model/src/model.rs).
        for eta in [[0.3, -0.2, 0.5], [-1.0, 0.7, 2.0], [0.0, 0.15, 0.0]] {
            let r = rotation(eta);
            let (sphi, cphi) = eta[0].sin_cos();
            let (sth, cth) = eta[1].sin_cos();
            let (spsi, cpsi) = eta[2].sin_cos();
            let thrust = [
                cpsi * sth * cphi + spsi * sphi,
                spsi * sth * cphi - cpsi * sphi,
                cth * cphi,
            ];
            close([r[0][2], r[1][2], r[2][2]], thrust);
            // Orthonormal: R R^T = I.
            for i in 0..3 {
                for k in 0..3 {
                    let d = dot(r[i], r[k]);
                    assert_abs_diff_eq!(d, if i == k { 1.0 } else { 0.0 }, epsilon = TOL);
                }
            }
        }
    }

    #[test]
    fn x_frame_at_trim_pitch() {
        // Drone 1 at the paper's trim: phi = psi = 0, theta = 0.15264932839526518 rad (8.746 deg,
        // the first row of scenario 2's trajectory.csv). R = Ry(theta): a body vector (bx, by, 0)
        // goes to (cos(theta) bx, by, -sin(theta) bx). With h = 0.25 / sqrt 2 = 0.1767766952966369,
        // cos(theta) = 0.9883717, sin(theta) = 0.1520572 (by hand, 7 digits):
        // rotor 1 (45 deg) = (0.1747211, 0.1767767, -0.0268802) from the centre.
        let th = 0.15264932839526518_f64;
        let r = x_frame([0.0, 1.5, 0.0], [0.0, th, 0.0], ARM_M);
        let hand = [
            [0.1747211, 1.5 + 0.1767767, -0.0268802],
            [-0.1747211, 1.5 + 0.1767767, 0.0268802],
            [-0.1747211, 1.5 - 0.1767767, 0.0268802],
            [0.1747211, 1.5 - 0.1767767, -0.0268802],
        ];
        for k in 0..4 {
            for a in 0..3 {
                // The hand values have 7 decimals.
                assert_abs_diff_eq!(r[k][a], hand[k][a], epsilon = 1e-7);
            }
        }
        // Every rotor stays at the arm length from the centre.
        for p in r {
            let d = sub(p, [0.0, 1.5, 0.0]);
            assert_abs_diff_eq!(dot(d, d).sqrt(), ARM_M, epsilon = TOL);
        }
    }

    #[test]
    fn x_frame_of_a_rolled_and_yawed_drone() {
        // phi = 90 deg, theta = 0, psi = 90 deg: R = Rz(90) Rx(90) maps body x -> ground y,
        // body y -> ground z (Rx(90): y -> z, then Rz leaves z). Rotor 1, body (h, h, 0), goes to
        // ground (0, h, h).
        let h = ARM_M * std::f64::consts::FRAC_1_SQRT_2;
        let q = std::f64::consts::FRAC_PI_2;
        let r = x_frame([1.0, 2.0, 3.0], [q, 0.0, q], ARM_M);
        close(r[0], [1.0, 2.0 + h, 3.0 + h]);
        close(r[1], [1.0, 2.0 - h, 3.0 + h]);
        close(r[2], [1.0, 2.0 - h, 3.0 - h]);
        close(r[3], [1.0, 2.0 + h, 3.0 - h]);
    }

    #[test]
    fn camera_projects_hand_computed_points() {
        // Eye on the +x axis at 5 m, looking at the origin: right = +y, up = +z.
        let cam = Camera::looking_at([0.0; 3], 0.0, 0.0, 5.0, 100.0, (200.0, 150.0));
        let (x, y) = cam.project([0.0; 3]).unwrap();
        assert_abs_diff_eq!(x, 200.0, epsilon = TOL);
        assert_abs_diff_eq!(y, 150.0, epsilon = TOL);
        // (0, 1, 0): 1 m right at depth 5: 100 / 5 = 20 px right.
        let (x, y) = cam.project([0.0, 1.0, 0.0]).unwrap();
        assert_abs_diff_eq!(x, 220.0, epsilon = 1e-9);
        assert_abs_diff_eq!(y, 150.0, epsilon = 1e-9);
        // (1, 0, 1): depth 4, 1 m up: 25 px up (screen y decreases).
        let (x, y) = cam.project([1.0, 0.0, 1.0]).unwrap();
        assert_abs_diff_eq!(x, 200.0, epsilon = 1e-9);
        assert_abs_diff_eq!(y, 125.0, epsilon = 1e-9);
        // Behind the camera and non-finite points are not drawn.
        assert_eq!(cam.project([6.0, 0.0, 0.0]), None);
        assert_eq!(cam.project([f64::NAN, 0.0, 0.0]), None);
    }

    #[test]
    fn scene_of_the_paper_trim_in_the_top_view() {
        // Two drones at the paper's trim (beta = 45 deg, L = 1 m): payload at
        // (0, 1.5, -1/sqrt 2), Drone 2 at (-sqrt 2, 1.5, 0) (rho2's horizontal part is flipped).
        let s2 = std::f64::consts::SQRT_2;
        let th = 0.15264932839526518_f64;
        let scene = Scene::new(
            &[[0.0, 1.5, 0.0], [-s2, 1.5, 0.0]],
            &[[0.0, th, 0.0], [0.0, -th, 0.0]],
            [-s2 / 2.0, 1.5, -s2 / 2.0],
            &[1.2, -0.1],
        );
        let top = TopView {
            scale: 100.0,
            origin: (0.0, 1.5),
            center: (300.0, 200.0),
        };
        let segs = scene.segments();
        assert_eq!(segs.len(), 6);
        // Cable 1 from the payload (-0.7071 m) to Drone 1 (0): screen x 229.29 -> 300, y 200.
        let (a, b, slack) = segs[4];
        let (pa, pb) = (top.project(a).unwrap(), top.project(b).unwrap());
        assert_abs_diff_eq!(pa.0, 300.0 - 50.0 * s2, epsilon = 1e-9);
        assert_abs_diff_eq!(pb.0, 300.0, epsilon = 1e-9);
        assert_abs_diff_eq!(pa.1, 200.0, epsilon = 1e-9);
        assert!(!slack);
        // Cable 2 has T < 0: slack. Its end is Drone 2 at screen x 300 - 141.42.
        let (_, b2, slack2) = segs[5];
        assert!(slack2);
        assert_abs_diff_eq!(
            top.project(b2).unwrap().0,
            300.0 - 100.0 * s2,
            epsilon = 1e-9
        );
        // Drone 1's diagonal rotor 1 -> rotor 3 in the top view: +-17.47 px in x, +-17.68 px in y.
        let (r1, r3, _) = segs[0];
        let (p1, p3) = (top.project(r1).unwrap(), top.project(r3).unwrap());
        assert_abs_diff_eq!(p1.0, 300.0 + 17.47211, epsilon = 1e-5);
        assert_abs_diff_eq!(p1.1, 200.0 - 17.67767, epsilon = 1e-5);
        assert_abs_diff_eq!(p3.0, 300.0 - 17.47211, epsilon = 1e-5);
        assert_abs_diff_eq!(p3.1, 200.0 + 17.67767, epsilon = 1e-5);
    }
}
