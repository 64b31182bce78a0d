//! Small dense matrices: just what exact discretization needs (product, LU solve, exponential).
//!
//! The controllers' realizations have at most a few dozen states, so a row-major `Vec<f64>` and
//! textbook algorithms are fast enough; a linear-algebra crate would add far more code to the
//! FMU binary than it saves here.

/// A row-major dense matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct Matrix {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Entries, row by row.
    pub data: Vec<f64>,
}

impl Matrix {
    /// All zeros.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        Matrix {
            rows,
            cols,
            data: vec![0.0; rows * cols],
        }
    }

    /// The identity.
    pub fn identity(n: usize) -> Self {
        let mut m = Matrix::zeros(n, n);
        for i in 0..n {
            m.data[i * n + i] = 1.0;
        }
        m
    }

    /// Entry (i, j).
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.data[i * self.cols + j]
    }

    /// Mutable entry (i, j).
    pub fn at_mut(&mut self, i: usize, j: usize) -> &mut f64 {
        &mut self.data[i * self.cols + j]
    }

    /// `self · other`.
    pub fn mul(&self, other: &Matrix) -> Matrix {
        let mut out = Matrix::zeros(self.rows, other.cols);
        for i in 0..self.rows {
            for k in 0..self.cols {
                let a = self.at(i, k);
                if a == 0.0 {
                    continue;
                }
                let row = &other.data[k * other.cols..(k + 1) * other.cols];
                let dst = &mut out.data[i * other.cols..(i + 1) * other.cols];
                for (d, b) in dst.iter_mut().zip(row) {
                    *d += a * b;
                }
            }
        }
        out
    }

    /// `self + k · other`.
    pub fn add_scaled(&self, k: f64, other: &Matrix) -> Matrix {
        let data = self
            .data
            .iter()
            .zip(&other.data)
            .map(|(a, b)| a + k * b)
            .collect();
        Matrix {
            rows: self.rows,
            cols: self.cols,
            data,
        }
    }

    /// `k · self`.
    pub fn scale(&self, k: f64) -> Matrix {
        Matrix {
            rows: self.rows,
            cols: self.cols,
            data: self.data.iter().map(|a| k * a).collect(),
        }
    }

    /// Maximum absolute column sum (the 1-norm).
    pub fn norm1(&self) -> f64 {
        (0..self.cols)
            .map(|j| (0..self.rows).map(|i| self.at(i, j).abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }

    /// The block `[r0, r0+rows) × [c0, c0+cols)`.
    pub fn block(&self, r0: usize, c0: usize, rows: usize, cols: usize) -> Matrix {
        let mut out = Matrix::zeros(rows, cols);
        for i in 0..rows {
            for j in 0..cols {
                *out.at_mut(i, j) = self.at(r0 + i, c0 + j);
            }
        }
        out
    }

    /// Solves `self · X = rhs` by LU with partial pivoting; `None` if singular.
    pub fn solve(&self, rhs: &Matrix) -> Option<Matrix> {
        let n = self.rows;
        let mut a = self.clone();
        let mut b = rhs.clone();
        for k in 0..n {
            let p = (k..n).max_by(|&i, &j| a.at(i, k).abs().total_cmp(&a.at(j, k).abs()))?;
            if a.at(p, k) == 0.0 || !a.at(p, k).is_finite() {
                return None;
            }
            if p != k {
                for j in 0..n {
                    a.data.swap(k * n + j, p * n + j);
                }
                for j in 0..b.cols {
                    b.data.swap(k * b.cols + j, p * b.cols + j);
                }
            }
            let pivot = a.at(k, k);
            for i in k + 1..n {
                let f = a.at(i, k) / pivot;
                if f == 0.0 {
                    continue;
                }
                for j in k..n {
                    let v = a.at(k, j);
                    *a.at_mut(i, j) -= f * v;
                }
                for j in 0..b.cols {
                    let v = b.at(k, j);
                    *b.at_mut(i, j) -= f * v;
                }
            }
        }
        for k in (0..n).rev() {
            for j in 0..b.cols {
                let mut s = b.at(k, j);
                for i in k + 1..n {
                    s -= a.at(k, i) * b.at(i, j);
                }
                *b.at_mut(k, j) = s / a.at(k, k);
            }
        }
        Some(b)
    }
}

/// The matrix exponential by scaling and squaring with the degree-13 Padé approximant
/// (Higham, "The scaling and squaring method for the matrix exponential revisited", 2005: the
/// algorithm behind `scipy.linalg.expm` and MATLAB's `expm`). `None` if the result is not finite.
pub fn expm(a: &Matrix) -> Option<Matrix> {
    const B: [f64; 14] = [
        64764752532480000.0,
        32382376266240000.0,
        7771770303897600.0,
        1187353796428800.0,
        129060195264000.0,
        10559470521600.0,
        670442572800.0,
        33522128640.0,
        1323241920.0,
        40840800.0,
        960960.0,
        16380.0,
        182.0,
        1.0,
    ];
    const THETA13: f64 = 5.371920351148152;
    let n = a.rows;
    let norm = a.norm1();
    if !norm.is_finite() {
        return None;
    }
    let s = if norm > THETA13 {
        (norm / THETA13).log2().ceil() as i32
    } else {
        0
    };
    let a = a.scale(0.5f64.powi(s));
    let i = Matrix::identity(n);
    let a2 = a.mul(&a);
    let a4 = a2.mul(&a2);
    let a6 = a4.mul(&a2);
    let u_inner = a6.scale(B[13]).add_scaled(B[11], &a4).add_scaled(B[9], &a2);
    let u_inner = a6
        .mul(&u_inner)
        .add_scaled(B[7], &a6)
        .add_scaled(B[5], &a4)
        .add_scaled(B[3], &a2)
        .add_scaled(B[1], &i);
    let u = a.mul(&u_inner);
    let v_inner = a6.scale(B[12]).add_scaled(B[10], &a4).add_scaled(B[8], &a2);
    let v = a6
        .mul(&v_inner)
        .add_scaled(B[6], &a6)
        .add_scaled(B[4], &a4)
        .add_scaled(B[2], &a2)
        .add_scaled(B[0], &i);
    let mut r = v.add_scaled(-1.0, &u).solve(&v.add_scaled(1.0, &u))?;
    for _ in 0..s {
        r = r.mul(&r);
    }
    r.data.iter().all(|x| x.is_finite()).then_some(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_rotation_and_jordan_block() {
        // exp([[0, w], [-w, 0]] t) is a rotation by w t.
        let w = 3.7;
        let m = Matrix {
            rows: 2,
            cols: 2,
            data: vec![0.0, w, -w, 0.0],
        };
        let e = expm(&m).unwrap();
        let want = [w.cos(), w.sin(), -w.sin(), w.cos()];
        for (x, y) in e.data.iter().zip(want) {
            assert!((x - y).abs() < 1e-14, "{e:?}");
        }
        // exp([[l, 1], [0, l]]) = e^l [[1, 1], [0, 1]], with a large norm to force squaring.
        let l = -40.0;
        let m = Matrix {
            rows: 2,
            cols: 2,
            data: vec![l, 1.0, 0.0, l],
        };
        let e = expm(&m).unwrap();
        let el = f64::exp(l);
        for (x, y) in e.data.iter().zip([el, el, 0.0, el]) {
            assert!((x - y).abs() <= 1e-13 * el, "{e:?}");
        }
    }

    #[test]
    fn solve_matches_inverse() {
        let a = Matrix {
            rows: 3,
            cols: 3,
            data: vec![0.0, 2.0, 1.0, 1.0, -1.0, 0.5, 3.0, 0.0, 1.0],
        };
        let x = a.solve(&Matrix::identity(3)).unwrap();
        let i = a.mul(&x);
        for (p, q) in i.data.iter().zip(Matrix::identity(3).data) {
            assert!((p - q).abs() < 1e-14);
        }
        assert!(Matrix::zeros(2, 2).solve(&Matrix::identity(2)).is_none());
    }
}
