//! Piecewise-linear input tables of time, for scenario torque and brake-pressure inputs.
//!
//! Owns [`Table`]: its construction rules (at least one point, finite values, strictly
//! increasing times) and its evaluation, which runs once per simulation step and therefore
//! allocates nothing and costs a binary search. It must not parse files; `crate::config`'s
//! scenario loader maps a [`TableError`] to the file position of the offending point.

use std::fmt;

/// Why a list of points does not make a table; `index` counts points from 0.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(missing_docs)] // each variant's doc names and explains its fields
pub enum TableError {
    /// No points at all.
    Empty,
    /// A time or value is NaN or infinite.
    NotFinite { index: usize },
    /// A time is not greater than the one before it.
    NotIncreasing { index: usize },
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TableError::Empty => write!(f, "a table needs at least one point"),
            TableError::NotFinite { index } => {
                write!(f, "point {index}: time and value must be finite numbers")
            }
            TableError::NotIncreasing { index } => {
                write!(f, "point {index}: times must be strictly increasing")
            }
        }
    }
}

impl std::error::Error for TableError {}

/// A function of time given by points `(t, y)`: linear between points, held at the first
/// value before the first point and at the last value after the last point.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    points: Vec<(f64, f64)>,
}

impl Table {
    /// A table through `points`, which must be non-empty, finite and strictly increasing in t.
    pub fn new(points: Vec<(f64, f64)>) -> Result<Table, TableError> {
        if points.is_empty() {
            return Err(TableError::Empty);
        }
        for (index, &(t, y)) in points.iter().enumerate() {
            if !t.is_finite() || !y.is_finite() {
                return Err(TableError::NotFinite { index });
            }
            if index > 0 && t <= points[index - 1].0 {
                return Err(TableError::NotIncreasing { index });
            }
        }
        Ok(Table { points })
    }

    /// A table holding `value` for all time.
    pub fn constant(value: f64) -> Result<Table, TableError> {
        Table::new(vec![(0.0, value)])
    }

    /// The points, in increasing time.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }

    /// The value at time `t`: O(log n), no allocation. A NaN `t` gives the first value.
    pub fn eval(&self, t: f64) -> f64 {
        let p = &self.points;
        let (t0, y0) = p[0];
        if t <= t0 || t.is_nan() {
            return y0;
        }
        let (tn, yn) = p[p.len() - 1];
        if t >= tn {
            return yn;
        }
        // First point strictly after t; 1 <= i <= len - 1 here.
        let i = p.partition_point(|&(ti, _)| ti <= t);
        let (ta, ya) = p[i - 1];
        let (tb, yb) = p[i];
        ya + (yb - ya) * ((t - ta) / (tb - ta))
    }

    /// The largest value of the table (over all time).
    pub fn max_value(&self) -> f64 {
        self.points
            .iter()
            .map(|&(_, y)| y)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The smallest value of the table (over all time).
    pub fn min_value(&self) -> f64 {
        self.points
            .iter()
            .map(|&(_, y)| y)
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_holds_at_both_ends() {
        let t = Table::new(vec![(1.0, 10.0), (3.0, 30.0), (4.0, 0.0)]).unwrap();
        assert_eq!(t.eval(-5.0), 10.0);
        assert_eq!(t.eval(1.0), 10.0);
        assert_eq!(t.eval(2.0), 20.0);
        assert_eq!(t.eval(3.0), 30.0);
        assert_eq!(t.eval(3.5), 15.0);
        assert_eq!(t.eval(4.0), 0.0);
        assert_eq!(t.eval(1e9), 0.0);
        assert_eq!(t.eval(f64::NAN), 10.0);
    }

    #[test]
    fn a_single_point_is_a_constant() {
        let t = Table::constant(7.5).unwrap();
        for x in [-1.0, 0.0, 0.5, 100.0] {
            assert_eq!(t.eval(x), 7.5);
        }
    }

    #[test]
    fn refuses_bad_point_lists() {
        assert_eq!(Table::new(vec![]), Err(TableError::Empty));
        assert_eq!(
            Table::new(vec![(0.0, 1.0), (f64::NAN, 2.0)]),
            Err(TableError::NotFinite { index: 1 })
        );
        assert_eq!(
            Table::new(vec![(0.0, f64::INFINITY)]),
            Err(TableError::NotFinite { index: 0 })
        );
        assert_eq!(
            Table::new(vec![(0.0, 1.0), (1.0, 2.0), (1.0, 3.0)]),
            Err(TableError::NotIncreasing { index: 2 })
        );
        assert_eq!(
            Table::new(vec![(2.0, 1.0), (1.0, 2.0)]),
            Err(TableError::NotIncreasing { index: 1 })
        );
    }

    #[test]
    fn agrees_with_a_linear_scan_on_a_dense_grid() {
        let pts: Vec<(f64, f64)> = (0..50)
            .map(|i| (i as f64 * 0.37, ((i * 7) % 11) as f64))
            .collect();
        let table = Table::new(pts.clone()).unwrap();
        for k in 0..2000 {
            let t = -1.0 + k as f64 * 0.01;
            let expected = if t <= pts[0].0 {
                pts[0].1
            } else if t >= pts[49].0 {
                pts[49].1
            } else {
                let j = pts.iter().position(|&(ti, _)| ti > t).unwrap();
                let (ta, ya) = pts[j - 1];
                let (tb, yb) = pts[j];
                ya + (yb - ya) * (t - ta) / (tb - ta)
            };
            assert!((table.eval(t) - expected).abs() < 1e-12, "t = {t}");
        }
    }
}
