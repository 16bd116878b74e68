//! The symmetric block-tridiagonal tangent (4×4 blocks, one per free node) and its O(n)
//! block factorisation.
//!
//! `K` has diagonal blocks `D_j` and super-diagonal blocks `U_j` (the sub-diagonal ones are
//! `U_jᵀ`). Block elimination gives the Schur complements
//! `S_0 = D_0`, `S_j = D_j − U_{j−1}ᵀ S_{j−1}⁻¹ U_{j−1}`; by Sylvester's law of inertia `K`
//! is positive definite exactly when every `S_j` is, which is how stability is read off for
//! free. Each `S_j` is inverted by Cholesky when it is positive definite and by LU with partial
//! pivoting otherwise, so indefinite tangents (overshooting Newton steps) still solve.
//!
//! ```
//! use ancf_core::tridiag::{BlockTridiag, Factor};
//! use nalgebra::{Matrix4, Vector4};
//! // The 1-D Laplacian in each of 4 uncoupled coordinates, 3 blocks.
//! let mut k = BlockTridiag::<f64, 3>::zeros(3);
//! for j in 0..3 { k.diag[j] = Matrix4::identity() * 2.0; }
//! for j in 0..2 { k.upper[j] = -Matrix4::identity(); }
//! let mut f = Factor::new(3);
//! assert!(k.factor_into(&mut f));
//! assert!(f.is_positive_definite());
//! let mut x = [Vector4::repeat(1.0); 3];
//! f.solve_in_place(&mut x);
//! assert!((x[1][0] - 2.0).abs() < 1e-12); // tridiag(-1, 2, -1) x = 1 gives x = (1.5, 2, 1.5)
//! ```

use nalgebra::{Matrix4, RealField, Vector4};

/// A block-tridiagonal matrix with room for `N` diagonal blocks.
#[derive(Clone, Debug)]
pub struct BlockTridiag<T, const N: usize> {
    /// Diagonal blocks `D_j`.
    pub diag: [Matrix4<T>; N],
    /// Super-diagonal blocks `U_j` (coupling block `j` to block `j + 1`).
    pub upper: [Matrix4<T>; N],
    /// Number of blocks in use.
    pub len: usize,
}

impl<T: RealField + Copy, const N: usize> BlockTridiag<T, N> {
    /// A zero matrix of `len` blocks (at most `N`).
    pub fn zeros(len: usize) -> Self {
        BlockTridiag {
            diag: [Matrix4::zeros(); N],
            upper: [Matrix4::zeros(); N],
            len: len.min(N),
        }
    }

    /// Sets every block in use to zero.
    pub fn clear(&mut self) {
        for j in 0..self.len {
            self.diag[j].fill(T::zero());
            self.upper[j].fill(T::zero());
        }
    }

    /// `y = K x` over the blocks in use.
    #[cfg(feature = "kernels")]
    pub fn mul_vec(&self, x: &[Vector4<T>], y: &mut [Vector4<T>]) {
        for j in 0..self.len {
            let mut v = self.diag[j] * x[j];
            if j + 1 < self.len {
                v += self.upper[j] * x[j + 1];
            }
            if j > 0 {
                v += self.upper[j - 1].tr_mul(&x[j - 1]);
            }
            y[j] = v;
        }
    }

    /// Factorises the matrix into `f`. `false` when a Schur complement is singular.
    pub fn factor_into(&self, f: &mut Factor<T, N>) -> bool {
        f.len = self.len;
        f.positive_definite = true;
        for j in 0..self.len {
            let s = if j > 0 {
                self.diag[j] - self.upper[j - 1].tr_mul(&f.w[j - 1])
            } else {
                self.diag[0]
            };
            let inv = match spd_inverse(&s) {
                Some(inv) => inv,
                None => {
                    f.positive_definite = false;
                    match s.lu().try_inverse() {
                        Some(inv) => inv,
                        None => return false,
                    }
                }
            };
            if !inv.iter().all(|v| v.is_finite()) {
                return false;
            }
            f.inv[j] = inv;
            if j + 1 < self.len {
                f.w[j] = inv * self.upper[j];
            }
        }
        true
    }
}

/// Inverse of a symmetric positive definite 4×4 matrix by Cholesky (reads the lower
/// triangle); `None` when it is not positive definite.
#[inline]
fn spd_inverse<T: RealField + Copy>(a: &Matrix4<T>) -> Option<Matrix4<T>> {
    let mut l = [[T::zero(); 4]; 4];
    for j in 0..4 {
        let mut s = a[(j, j)];
        for k in 0..j {
            s -= l[j][k] * l[j][k];
        }
        if !s.is_finite() || s <= T::zero() {
            return None;
        }
        let d = s.sqrt();
        l[j][j] = d;
        for i in j + 1..4 {
            let mut t = a[(i, j)];
            for k in 0..j {
                t -= l[i][k] * l[j][k];
            }
            l[i][j] = t / d;
        }
    }
    // Inverse of L (lower triangular), then A⁻¹ = L⁻ᵀ L⁻¹.
    let mut li = [[T::zero(); 4]; 4];
    for j in 0..4 {
        li[j][j] = T::one() / l[j][j];
        for i in j + 1..4 {
            let mut t = T::zero();
            for k in j..i {
                t += l[i][k] * li[k][j];
            }
            li[i][j] = -t / l[i][i];
        }
    }
    let mut inv = Matrix4::zeros();
    for i in 0..4 {
        for j in i..4 {
            let mut t = T::zero();
            for k in j..4 {
                t += li[k][i] * li[k][j];
            }
            inv[(i, j)] = t;
            inv[(j, i)] = t;
        }
    }
    Some(inv)
}

/// A factorised block-tridiagonal matrix: `S_j⁻¹` and `W_j = S_j⁻¹ U_j` per block.
#[derive(Clone, Debug)]
pub struct Factor<T, const N: usize> {
    inv: [Matrix4<T>; N],
    w: [Matrix4<T>; N],
    len: usize,
    positive_definite: bool,
}

impl<T: RealField + Copy, const N: usize> Factor<T, N> {
    /// Room for a factorisation of `len` blocks.
    pub fn new(len: usize) -> Self {
        Factor {
            inv: [Matrix4::zeros(); N],
            w: [Matrix4::zeros(); N],
            len: len.min(N),
            positive_definite: false,
        }
    }

    /// Whether the factorised matrix is positive definite (for a tangent: a stable
    /// equilibrium).
    pub fn is_positive_definite(&self) -> bool {
        self.positive_definite
    }

    /// Solves `K x = b` in place (`b` holds at least `len` blocks).
    pub fn solve_in_place(&self, b: &mut [Vector4<T>]) {
        let n = self.len;
        if n == 0 {
            return;
        }
        for j in 1..n {
            let prev = b[j - 1];
            b[j] -= self.w[j - 1].tr_mul(&prev);
        }
        b[n - 1] = self.inv[n - 1] * b[n - 1];
        for j in (0..n - 1).rev() {
            let next = b[j + 1];
            b[j] = self.inv[j] * b[j] - self.w[j] * next;
        }
    }
}
