//! Non-dominated sets and the hypervolume indicator, for minimized objectives.
//!
//! - `a` dominates `b` when `a_k <= b_k` for every k and `a_k < b_k` for some k;
//! - the hypervolume of a set against a reference point `r` is the Lebesgue measure of
//!   `{ y : some point p of the set has p <= y <= r }` (Zitzler and Thiele, 1998). It is computed
//!   exactly by slicing along the last objective (the HSO scheme of While et al., 2006): sort by the
//!   last objective, and sum slab height times the (d-1)-dimensional hypervolume of the points at
//!   or below the slab; two objectives by a sweep. About `n^(d-1) log n` operations for n points:
//!   fine for the few objectives and the few hundred points of a tuning front.

/// True when `a` dominates `b` (both minimized; same length).
pub fn dominates(a: &[f64], b: &[f64]) -> bool {
    let mut strictly = false;
    for (x, y) in a.iter().zip(b) {
        if x > y {
            return false;
        }
        if x < y {
            strictly = true;
        }
    }
    strictly
}

/// True when `a <= b` in every objective.
pub fn weakly_dominates(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x <= y)
}

/// Indices of the non-dominated points of `points` (in their input order). Of equal points the
/// first is kept.
pub fn non_dominated(points: &[Vec<f64>]) -> Vec<usize> {
    (0..points.len())
        .filter(|&i| {
            !points.iter().enumerate().any(|(j, q)| {
                dominates(q, &points[i]) || (j < i && q.as_slice() == points[i].as_slice())
            })
        })
        .collect()
}

/// The hypervolume dominated by `points` and bounded by `reference` (every point's coordinates
/// beyond the reference are clipped to it, so such a point adds nothing in that objective).
pub fn hypervolume(points: &[Vec<f64>], reference: &[f64]) -> f64 {
    let clipped: Vec<Vec<f64>> = points
        .iter()
        .filter(|p| p.iter().zip(reference).all(|(x, r)| x < r))
        .cloned()
        .collect();
    hso(clipped, reference)
}

fn hso(mut pts: Vec<Vec<f64>>, r: &[f64]) -> f64 {
    let d = r.len();
    if pts.is_empty() || d == 0 {
        return 0.0;
    }
    if d == 1 {
        let best = pts.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
        return (r[0] - best).max(0.0);
    }
    if d == 2 {
        // Sweep along the first objective, the best second objective so far bounding each strip.
        pts.sort_by(|a, b| a[0].total_cmp(&b[0]));
        let mut area = 0.0;
        let mut best_y = r[1];
        for i in 0..pts.len() {
            best_y = best_y.min(pts[i][1]);
            let next_x = pts.get(i + 1).map_or(r[0], |p| p[0]);
            area += (next_x - pts[i][0]) * (r[1] - best_y);
        }
        return area;
    }
    let last = d - 1;
    pts.sort_by(|a, b| a[last].total_cmp(&b[last]));
    let mut total = 0.0;
    // The points at or below the current slab, projected (dominated ones are dropped from 4-D on,
    // where the lower levels cost more than the filter; they never change the volume).
    let mut below: Vec<Vec<f64>> = Vec::new();
    for i in 0..pts.len() {
        below.push(pts[i][..last].to_vec());
        let top = pts.get(i + 1).map_or(r[last], |p| p[last]);
        let h = top - pts[i][last];
        if h > 0.0 {
            if d >= 4 {
                let keep = non_dominated(&below);
                below = keep.into_iter().map(|k| below[k].clone()).collect();
            }
            total += h * hso(below.clone(), &r[..last]);
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominance_and_fronts() {
        assert!(dominates(&[1.0, 2.0], &[1.0, 3.0]));
        assert!(!dominates(&[1.0, 2.0], &[1.0, 2.0]));
        assert!(!dominates(&[0.0, 3.0], &[1.0, 2.0]));
        let pts = vec![
            vec![1.0, 3.0],
            vec![2.0, 2.0],
            vec![3.0, 3.0],
            vec![2.0, 2.0],
            vec![3.0, 1.0],
        ];
        assert_eq!(non_dominated(&pts), vec![0, 1, 4]);
    }

    #[test]
    fn hypervolume_of_known_sets() {
        // Three staircase points in 2-D against (4, 4): 3*1 + 2*1 + 1*1 (exact in binary).
        let pts = vec![vec![1.0, 3.0], vec![2.0, 2.0], vec![3.0, 1.0]];
        assert_eq!(hypervolume(&pts, &[4.0, 4.0]), 6.0);
        // One point: a box; a point beyond the reference adds nothing.
        assert_eq!(hypervolume(&[vec![1.0, 2.0, 3.0]], &[2.0, 4.0, 7.0]), 8.0);
        assert_eq!(hypervolume(&[vec![5.0, 0.0]], &[4.0, 4.0]), 0.0);
        // Two overlapping 3-D boxes: 2*1*2 + 1*2*2 - 1*1*2 (their intersection) = 6.
        let two = vec![vec![0.0, 1.0, 0.0], vec![1.0, 0.0, 0.0]];
        assert_eq!(hypervolume(&two, &[2.0, 2.0, 2.0]), 6.0);
        // A 4-D check against inclusion-exclusion: two unit-offset boxes in [0, 2]^4.
        let four = vec![vec![0.0, 1.0, 0.0, 1.0], vec![1.0, 0.0, 1.0, 0.0]];
        assert_eq!(hypervolume(&four, &[2.0; 4]), 4.0 + 4.0 - 1.0);
        // Integer points in [0, 4)^4 against (4, 4, 4, 4): the volume is the number of unit cells
        // whose lower corner some point weakly dominates (an exact count, no tolerance).
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) % 4) as f64
        };
        let pts4: Vec<Vec<f64>> = (0..25).map(|_| (0..4).map(|_| next()).collect()).collect();
        let mut cells = 0.0;
        for c in 0..256usize {
            let corner: Vec<f64> = (0..4).map(|k| ((c >> (2 * k)) & 3) as f64).collect();
            if pts4.iter().any(|p| weakly_dominates(p, &corner)) {
                cells += 1.0;
            }
        }
        assert_eq!(hypervolume(&pts4, &[4.0; 4]), cells);
        // Dominated points change nothing.
        let mut more = pts.clone();
        more.push(vec![3.5, 3.5]);
        assert_eq!(hypervolume(&more, &[4.0, 4.0]), 6.0);
    }
}
