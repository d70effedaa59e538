//! Contour lines by marching squares, joined into polylines.
//!
//! `values[j * nx + i]` is the value at the grid point `(xs(i), ys(j))`. A contour crosses a
//! grid edge where the values at its two ends lie on opposite sides of the level (a value equal
//! to the level counts as above), at the linearly interpolated point. Each cell joins its
//! crossings in pairs; in a saddle cell (four crossings) the mean of the corners decides which.
//! Segments are then chained through the edges they share, so a dashed contour is one path and
//! its dash pattern runs on instead of restarting in every cell.

use std::collections::HashMap;

/// A grid edge: the flat indices of its two end points, smaller first.
type Edge = (usize, usize);

/// The contour polylines of `values` at `level`, in the coordinates of `xs` and `ys`.
pub(crate) fn polylines(
    xs: &[f64],
    ys: &[f64],
    values: &[f64],
    level: f64,
) -> Vec<Vec<(f64, f64)>> {
    let nx = xs.len();
    let point = |k: usize| (xs[k % nx], ys[k / nx]);
    let above = |k: usize| values[k] - level >= 0.0;
    let edge = |a: usize, b: usize| -> Option<Edge> {
        (above(a) != above(b)).then_some((a.min(b), a.max(b)))
    };
    // The crossing on an edge, always interpolated from its smaller end so that the two cells
    // sharing an edge get the same point.
    let crossing = |(a, b): Edge| {
        let (va, vb) = (values[a] - level, values[b] - level);
        let f = va / (va - vb);
        let (pa, pb) = (point(a), point(b));
        (pa.0 + (pb.0 - pa.0) * f, pa.1 + (pb.1 - pa.1) * f)
    };

    let mut segments: Vec<(Edge, Edge)> = Vec::new();
    for j in 0..ys.len().saturating_sub(1) {
        for i in 0..nx.saturating_sub(1) {
            // Corners counter-clockwise; edge k runs from corner k to corner k + 1.
            let c = [
                j * nx + i,
                j * nx + i + 1,
                (j + 1) * nx + i + 1,
                (j + 1) * nx + i,
            ];
            let edges: Vec<Option<Edge>> = (0..4).map(|k| edge(c[k], c[(k + 1) % 4])).collect();
            let hits: Vec<Edge> = edges.iter().flatten().copied().collect();
            match hits.len() {
                2 => segments.push((hits[0], hits[1])),
                4 => {
                    let mean = c.iter().map(|&k| values[k] - level).sum::<f64>() / 4.0;
                    let e = |k: usize| edges[k].expect("saddle: every edge is crossed");
                    if (mean >= 0.0) == above(c[0]) {
                        // Corner 0's side joins the centre: corners 1 and 3 are cut off.
                        segments.push((e(0), e(1)));
                        segments.push((e(2), e(3)));
                    } else {
                        segments.push((e(3), e(0)));
                        segments.push((e(1), e(2)));
                    }
                }
                _ => {}
            }
        }
    }

    let mut at_edge: HashMap<Edge, Vec<usize>> = HashMap::new();
    for (s, (a, b)) in segments.iter().enumerate() {
        at_edge.entry(*a).or_default().push(s);
        at_edge.entry(*b).or_default().push(s);
    }
    let mut used = vec![false; segments.len()];
    let mut lines = Vec::new();
    for start in 0..segments.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        let (a, b) = segments[start];
        let mut chain = vec![a, b];
        // Extend forward from the last edge, then backward from the first.
        for forward in [true, false] {
            loop {
                let end = if forward {
                    chain[chain.len() - 1]
                } else {
                    chain[0]
                };
                let next = at_edge[&end].iter().copied().find(|&s| !used[s]);
                let Some(s) = next else { break };
                used[s] = true;
                let (p, q) = segments[s];
                let other = if p == end { q } else { p };
                if forward {
                    chain.push(other);
                } else {
                    chain.insert(0, other);
                }
            }
        }
        lines.push(chain.into_iter().map(crossing).collect());
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_contour_of_a_linear_field() {
        // v = x on a 3 × 3 grid; the level 0.5 is the line x = 0.5, one polyline of 3 points.
        let xs = [0.0, 1.0, 2.0];
        let ys = [0.0, 10.0, 20.0];
        let values = [0.0, 1.0, 2.0, 0.0, 1.0, 2.0, 0.0, 1.0, 2.0];
        let lines = polylines(&xs, &ys, &values, 0.5);
        assert_eq!(lines.len(), 1);
        assert_eq!(lines[0].len(), 3);
        assert!(lines[0].iter().all(|(x, _)| (x - 0.5).abs() < 1e-12));
    }

    #[test]
    fn closed_contour_is_one_closed_polyline() {
        // v = x² + y² on a 9 × 9 grid over [−2, 2]²; the level 1 is a closed ring.
        let g: Vec<f64> = (0..9).map(|i| -2.0 + 0.5 * i as f64).collect();
        let values: Vec<f64> = g
            .iter()
            .flat_map(|&y| g.iter().map(move |&x| x * x + y * y))
            .collect();
        let lines = polylines(&g, &g, &values, 1.0);
        assert_eq!(lines.len(), 1);
        let ring = &lines[0];
        assert_eq!(ring.first(), ring.last(), "closed");
        // Linear interpolation of x² + y² along edges stays within 0.1 of the unit circle here.
        assert!(ring.iter().all(|(x, y)| (x.hypot(*y) - 1.0).abs() < 0.1));
    }
}
