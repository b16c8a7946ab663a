//! Piecewise-linear functions given as points, the form every table parameter takes.

/// A piecewise-linear function through `(x, y)` points with strictly ascending x, held constant
/// beyond the first and last point.
///
/// A `points` parameter arrives as a flat list `x0, y0, x1, y1, …` (the host has already checked
/// that x ascends and that the values lie in range); [`PiecewiseLinear::from_flat`] reads it.
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewiseLinear {
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// Each segment's slope, so evaluating is a multiply, not a divide (a divide costs as much
    /// as the rest of the evaluation together).
    slopes: Vec<f64>,
    /// For tables of up to `SCAN + 2` points (hand-written tables are): the inner x values
    /// padded with +inf, so finding a segment is a fixed count of compares, with no loop
    /// (WebAssembly charges fuel per loop iteration) and no branch.
    inner: Option<[f64; SCAN]>,
}

/// How many inner points a table may have and still be searched without a loop; larger tables
/// are bisected.
const SCAN: usize = 4;

impl PiecewiseLinear {
    /// From a flat `x0, y0, x1, y1, …` list. Errors on an odd length, no points, or x not
    /// strictly ascending.
    pub fn from_flat(flat: &[f64]) -> Result<Self, String> {
        if !flat.len().is_multiple_of(2) || flat.is_empty() {
            return Err(format!(
                "a table needs (x, y) pairs, got {} numbers",
                flat.len()
            ));
        }
        let (xs, ys): (Vec<f64>, Vec<f64>) = flat.chunks(2).map(|p| (p[0], p[1])).unzip();
        if xs
            .windows(2)
            .any(|w| w[0].partial_cmp(&w[1]) != Some(std::cmp::Ordering::Less))
        {
            return Err("table x values must ascend strictly".into());
        }
        let slopes = (1..xs.len())
            .map(|k| (ys[k] - ys[k - 1]) / (xs[k] - xs[k - 1]))
            .collect();
        // Inner points are xs[1..last]; slot i holds xs[i + 1] while that is one.
        let inner = (xs.len() <= SCAN + 2).then(|| {
            std::array::from_fn(|i| {
                if i + 2 < xs.len() {
                    xs[i + 1]
                } else {
                    f64::INFINITY
                }
            })
        });
        Ok(PiecewiseLinear {
            xs,
            ys,
            slopes,
            inner,
        })
    }

    /// The points' x values.
    pub fn xs(&self) -> &[f64] {
        &self.xs
    }

    /// The points' y values.
    pub fn ys(&self) -> &[f64] {
        &self.ys
    }

    /// The function's value at `x`.
    pub fn eval(&self, x: f64) -> f64 {
        let (xs, ys) = (&self.xs, &self.ys);
        let last = xs.len() - 1;
        if x <= xs[0] {
            return ys[0];
        }
        if x >= xs[last] {
            return ys[last];
        }
        // The segment x is in: x lies strictly inside (xs[0], xs[last]), so it is the count of
        // inner points at or left of x.
        let k = match &self.inner {
            Some(padded) => padded.iter().map(|&p| usize::from(p <= x)).sum(),
            None => xs[1..last].partition_point(|&p| p <= x),
        };
        ys[k] + self.slopes[k] * (x - xs[k])
    }
}

impl PiecewiseLinear {
    /// The function at `n` evenly spaced points over [0, 1] (`i / (n - 1)`; just 0 for `n = 1`),
    /// walking the segments once instead of searching for each point.
    pub fn eval_over_unit(&self, n: usize) -> Vec<f64> {
        let mut j = 0;
        let last = self.xs.len() - 1;
        (0..n)
            .map(|i| {
                let x = if n == 1 {
                    0.0
                } else {
                    i as f64 / (n - 1) as f64
                };
                if x <= self.xs[0] {
                    return self.ys[0];
                }
                if x >= self.xs[last] {
                    return self.ys[last];
                }
                while self.xs[j + 1] <= x {
                    j += 1;
                }
                self.ys[j] + self.slopes[j] * (x - self.xs[j])
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_holds_the_ends() {
        let f = PiecewiseLinear::from_flat(&[-1.0, -2.0, 0.0, 0.0, 1.0, 4.0]).unwrap();
        assert_eq!(f.eval(-5.0), -2.0);
        assert_eq!(f.eval(-0.5), -1.0);
        assert_eq!(f.eval(0.0), 0.0);
        assert_eq!(f.eval(0.25), 1.0);
        assert_eq!(f.eval(1.0), 4.0);
        assert_eq!(f.eval(9.0), 4.0);
    }

    #[test]
    fn eval_over_unit_agrees_with_eval() {
        let f = PiecewiseLinear::from_flat(&[0.1, 1.0, 0.4, -2.0, 0.45, 3.0, 0.9, 0.5]).unwrap();
        for n in [1, 2, 7, 101] {
            let fast = f.eval_over_unit(n);
            for (i, y) in fast.iter().enumerate() {
                let x = if n == 1 {
                    0.0
                } else {
                    i as f64 / (n - 1) as f64
                };
                assert_eq!(*y, f.eval(x), "n {n} i {i}");
            }
        }
    }

    #[test]
    fn rejects_bad_tables() {
        assert!(PiecewiseLinear::from_flat(&[]).is_err());
        assert!(PiecewiseLinear::from_flat(&[0.0, 1.0, 2.0]).is_err());
        assert!(PiecewiseLinear::from_flat(&[0.0, 1.0, 0.0, 2.0]).is_err());
    }
}
