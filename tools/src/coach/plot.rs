//! The terminal coach's force plot: a series drawn as rows of characters (`█` under the curve),
//! with the target force marked (`─`) and the axis labelled in newtons. Written here: a
//! dozen lines of text layout, which a plotting crate would not make shorter.

/// The rows of a plot of `ys` (N) in `width` columns × `height` rows, with `target_n` marked.
pub fn plot(ys: &[f64], target_n: f64, width: usize, height: usize) -> Vec<String> {
    if ys.is_empty() || width == 0 || height == 0 {
        return vec!["(no force samples in the stroke)".into()];
    }
    // Each column is the mean of its samples.
    let cols: Vec<f64> = (0..width.min(ys.len()))
        .map(|c| {
            let n = width.min(ys.len());
            let (a, b) = (
                c * ys.len() / n,
                ((c + 1) * ys.len() / n).max(c * ys.len() / n + 1),
            );
            ys[a..b].iter().sum::<f64>() / (b - a) as f64
        })
        .collect();
    // The axis spans the samples and the target, padded by a tenth: a controlled force varies
    // little around its target, and an axis from 0 would show a flat block.
    let hi = cols.iter().copied().fold(target_n, f64::max);
    let lo = cols.iter().copied().fold(target_n, f64::min);
    let pad = 0.1 * (hi - lo).max(1e-3);
    let (bottom, top) = ((lo - pad).max(0.0), hi + pad);
    let level = |v: f64| (((v - bottom) / (top - bottom)) * height as f64).round() as usize;
    let target_row = level(target_n).max(1);
    (1..=height)
        .rev()
        .map(|row| {
            let label = if row == height {
                format!("{top:>5.2} N ┤")
            } else if row == target_row {
                format!("{target_n:>5.2} N ┤")
            } else if row == 1 {
                format!("{bottom:>5.2} N ┤")
            } else {
                "        │".to_string()
            };
            let line: String = cols
                .iter()
                .map(|v| {
                    if level(*v) >= row {
                        '█'
                    } else if row == target_row {
                        '─'
                    } else {
                        ' '
                    }
                })
                .collect();
            format!("{label}{line}")
        })
        .chain(std::iter::once(format!(
            "        └{}",
            "─".repeat(cols.len())
        )))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ramp_fills_from_the_right_and_marks_the_target() {
        let ys: Vec<f64> = (0..100).map(|i| i as f64 / 50.0).collect();
        let rows = plot(&ys, 1.0, 20, 6);
        assert_eq!(rows.len(), 7);
        // The bottom data row is full at the right end, empty at the left.
        let bottom: Vec<char> = rows[5].chars().skip(9).collect();
        assert_eq!(bottom.last(), Some(&'█'));
        assert_eq!(bottom.first(), Some(&' '));
        assert!(rows.iter().any(|r| r.contains("1.00 N") && r.contains('─')));
        assert_eq!(plot(&[], 1.0, 20, 6).len(), 1);
    }
}
