//! Contour lines by marching squares.

/// Line segments where `values`, interpolated linearly along the cell edges (row-major,
/// `values[j * nx + i]` at the point `(xs[i], ys[j])`) crosses `level`. Coordinates are those of
/// `xs` and `ys` (pixels, here).
pub(crate) fn segments(
    xs: &[f64],
    ys: &[f64],
    values: &[f64],
    level: f64,
) -> Vec<((f64, f64), (f64, f64))> {
    let nx = xs.len();
    let at = |i: usize, j: usize| values[j * nx + i] - level;
    let mut out = Vec::new();
    for j in 0..ys.len().saturating_sub(1) {
        for i in 0..nx.saturating_sub(1) {
            // Corners counter-clockwise: 0 (i, j), 1 (i+1, j), 2 (i+1, j+1), 3 (i, j+1).
            let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let v: Vec<f64> = corners.iter().map(|&(a, b)| at(a, b)).collect();
            let p: Vec<(f64, f64)> = corners.iter().map(|&(a, b)| (xs[a], ys[b])).collect();
            // The crossing on edge k (from corner k to corner k+1), if the signs differ.
            let crossing = |k: usize| -> Option<(f64, f64)> {
                let (a, b) = (k, (k + 1) % 4);
                if (v[a] >= 0.0) == (v[b] >= 0.0) {
                    return None;
                }
                let f = v[a] / (v[a] - v[b]);
                Some((
                    p[a].0 + (p[b].0 - p[a].0) * f,
                    p[a].1 + (p[b].1 - p[a].1) * f,
                ))
            };
            let hits: Vec<(usize, (f64, f64))> =
                (0..4).filter_map(|k| crossing(k).map(|c| (k, c))).collect();
            match hits.len() {
                2 => out.push((hits[0].1, hits[1].1)),
                4 => {
                    // Saddle: the mean of the corners decides which pairs of edges connect.
                    let centre_above = v.iter().sum::<f64>() / 4.0 >= 0.0;
                    let corner0_above = v[0] >= 0.0;
                    let c = |k: usize| hits[k].1;
                    if centre_above == corner0_above {
                        // Corner 0's region reaches the centre: cut off corners 1 and 3.
                        out.push((c(0), c(1)));
                        out.push((c(2), c(3)));
                    } else {
                        out.push((c(3), c(0)));
                        out.push((c(1), c(2)));
                    }
                }
                _ => {}
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_contour_of_a_linear_field() {
        // v = x on a 3 × 2 grid; the level 0.5 crosses at x = 0.5 on both rows.
        let xs = [0.0, 1.0, 2.0];
        let ys = [0.0, 10.0];
        let values = [0.0, 1.0, 2.0, 0.0, 1.0, 2.0];
        let segs = segments(&xs, &ys, &values, 0.5);
        assert_eq!(segs.len(), 1);
        let ((x1, _), (x2, _)) = segs[0];
        assert!((x1 - 0.5).abs() < 1e-12 && (x2 - 0.5).abs() < 1e-12);
    }
}
