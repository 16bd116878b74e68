//! The block-tridiagonal factorisation against dense nalgebra references: LU solves,
//! symmetric eigenvalues (definiteness), the product, and singular matrices.
//!
//! Run with `cargo test --release --test tridiag`.

mod common;

use ancf_core::tridiag::{BlockTridiag, Factor};
use nalgebra::{DVector, Matrix4, Vector4};

use common::{dense, Rng};

fn matrix(rng: &mut Rng) -> Matrix4<f64> {
    Matrix4::from_fn(|_, _| rng.sym())
}

fn symmetric(rng: &mut Rng) -> Matrix4<f64> {
    let a = matrix(rng);
    (a + a.transpose()) * 0.5
}

fn vector(rng: &mut Rng) -> Vector4<f64> {
    Vector4::from_fn(|_, _| rng.sym())
}

const CAP: usize = 20;

fn flat(x: &[Vector4<f64>]) -> DVector<f64> {
    DVector::from_iterator(4 * x.len(), x.iter().flat_map(|v| v.iter().copied()))
}

/// Random symmetric blocks with random couplings; each row's diagonal entry is then set to
/// `sign · (sum of |off-diagonal entries in the row| + margin)`, so the matrix is strictly
/// diagonally dominant (well conditioned) with the given signs: all +1 gives an SPD matrix,
/// mixed signs a symmetric indefinite one.
fn dominant(len: usize, rng: &mut Rng, signs: &[f64]) -> BlockTridiag<f64, CAP> {
    let mut k = BlockTridiag::<f64, CAP>::zeros(len);
    let scale = 10f64.powf(3.0 * rng.sym()); // overall scale 1e-3 .. 1e3
    for j in 0..len {
        k.diag[j] = symmetric(rng) * scale;
        if j + 1 < len {
            k.upper[j] = matrix(rng) * scale;
        }
    }
    let d = dense(&k);
    for j in 0..len {
        for r in 0..4 {
            let row = 4 * j + r;
            let off: f64 = (0..4 * len)
                .filter(|&c| c != row)
                .map(|c| d[(row, c)].abs())
                .sum();
            k.diag[j][(r, r)] = signs[row] * (off + scale * (0.1 + rng.sym().abs()));
        }
    }
    k
}

fn relative_error(x: &DVector<f64>, reference: &DVector<f64>) -> f64 {
    (x - reference).amax() / reference.amax()
}

fn solve_with(k: &BlockTridiag<f64, CAP>, b: &[Vector4<f64>]) -> (bool, bool, Vec<Vector4<f64>>) {
    let mut f = Factor::<f64, CAP>::new(k.len);
    let ok = k.factor_into(&mut f);
    let mut x = b.to_vec();
    if ok {
        f.solve_in_place(&mut x);
    }
    (ok, f.is_positive_definite(), x)
}

/// Solve against a dense LU, the product against a dense product, and the product–solve
/// round trip, for SPD and indefinite matrices of 1..20 blocks.
#[test]
fn solves_match_dense_lu() {
    let mut rng = Rng::new(11);
    let mut indefinite_seen = 0;
    for len in 1..=CAP {
        for case in 0..6 {
            let spd = case % 2 == 0;
            let signs: Vec<f64> = (0..4 * len)
                .map(|i| {
                    if spd {
                        1.0
                    } else if i == (case * 7 + len) % (4 * len) {
                        // at least one negative sign, at a varying place (also the last row)
                        -1.0
                    } else if rng.sym() < -0.5 {
                        -1.0
                    } else {
                        1.0
                    }
                })
                .collect();
            if !spd {
                indefinite_seen += 1;
            }
            let k = dominant(len, &mut rng, &signs);
            let kd = dense(&k);
            let b: Vec<Vector4<f64>> = (0..len).map(|_| vector(&mut rng)).collect();
            let (ok, pd, x) = solve_with(&k, &b);
            assert!(ok, "{len} blocks, case {case}: factorisation failed");
            assert_eq!(pd, spd, "{len} blocks, case {case}: definiteness");
            let reference = kd.clone().lu().solve(&flat(&b)).unwrap();
            let err = relative_error(&flat(&x), &reference);
            assert!(
                err <= 1e-10,
                "{len} blocks, case {case} (spd {spd}): solve differs from dense LU by {err:e}"
            );
            // mul_vec against the dense product.
            let xs: Vec<Vector4<f64>> = (0..len).map(|_| vector(&mut rng)).collect();
            let mut y = vec![Vector4::zeros(); len];
            k.mul_vec(&xs, &mut y);
            let yd = &kd * flat(&xs);
            let perr = (flat(&y) - &yd).amax() / (kd.amax() * flat(&xs).amax());
            assert!(perr <= 1e-14, "{len} blocks: mul_vec differs by {perr:e}");
            // Round trip: solve(K x) = x.
            let (_, _, back) = solve_with(&k, &y);
            let rerr = relative_error(&flat(&back), &flat(&xs));
            assert!(rerr <= 1e-10, "{len} blocks: round trip error {rerr:e}");
        }
    }
    assert!(indefinite_seen > 0);
}

/// Definiteness against dense symmetric eigenvalues, also close to the boundary: an SPD
/// matrix shifted by `σ I` just below and just above its smallest eigenvalue (so the shifted
/// matrix has one eigenvalue of about ±1 % of the smallest one's size, anywhere in the
/// spectrum's eigenvector structure), and general random symmetric matrices.
#[test]
fn definiteness_matches_dense_eigenvalues() {
    let mut rng = Rng::new(12);
    let mut counts = [0usize; 2];
    for len in 1..=CAP {
        for case in 0..8 {
            let mut k = if case < 4 {
                let signs = vec![1.0; 4 * len];
                dominant(len, &mut rng, &signs)
            } else {
                let mut k = BlockTridiag::<f64, CAP>::zeros(len);
                for j in 0..len {
                    k.diag[j] = symmetric(&mut rng) + Matrix4::identity() * (2.0 + 1.5 * rng.sym());
                    if j + 1 < len {
                        k.upper[j] = matrix(&mut rng) * 0.5;
                    }
                }
                k
            };
            if case < 4 {
                let ev = dense(&k).symmetric_eigenvalues();
                let lmin = ev.min();
                let gap = 0.01 * lmin.abs().max(1e-3 * ev.amax());
                // cases 0, 1: just positive definite; 2, 3: one eigenvalue just below zero.
                let shift = if case < 2 { lmin - gap } else { lmin + gap };
                for j in 0..len {
                    k.diag[j] -= Matrix4::identity() * shift;
                }
            }
            let kd = dense(&k);
            let ev = kd.clone().symmetric_eigenvalues();
            let (lmin, lmax) = (ev.min(), ev.amax());
            if lmin.abs() < 1e-8 * lmax {
                continue; // too close to singular for either answer to be meaningful
            }
            let want = lmin > 0.0;
            let mut f = Factor::<f64, CAP>::new(len);
            let ok = k.factor_into(&mut f);
            assert!(
                ok,
                "{len} blocks, case {case}: factorisation failed (λmin {lmin:e})"
            );
            assert_eq!(
                f.is_positive_definite(),
                want,
                "{len} blocks, case {case}: λmin {lmin:e}, λmax {lmax:e}"
            );
            counts[want as usize] += 1;
            // The solve still works for well-conditioned ones, definite or not.
            if lmin.abs() > 1e-3 * lmax {
                let b: Vec<Vector4<f64>> = (0..len).map(|_| vector(&mut rng)).collect();
                let mut x = b.clone();
                f.solve_in_place(&mut x);
                let residual = (&kd * flat(&x) - flat(&b)).amax();
                let bound = 1e-10 * kd.amax() * flat(&x).amax();
                assert!(
                    residual <= bound,
                    "{len} blocks, case {case}: residual {residual:e} > {bound:e}"
                );
            }
        }
    }
    assert!(
        counts[0] > 20 && counts[1] > 20,
        "too few cases: {counts:?}"
    );
}

/// Exactly singular matrices are reported, never "solved": a zero matrix, a zero block
/// row/column anywhere, and a block whose Schur complement has a zero row and column.
#[test]
fn singular_matrices_are_refused() {
    let mut rng = Rng::new(13);
    for len in 1..=CAP {
        let mut f = Factor::<f64, CAP>::new(len);
        let zero = BlockTridiag::<f64, CAP>::zeros(len);
        assert!(!zero.factor_into(&mut f), "{len} zero blocks factorised");
        assert!(!f.is_positive_definite());
        for at in 0..len {
            let signs = vec![1.0; 4 * len];
            let mut k = dominant(len, &mut rng, &signs);
            // Block row and column `at` zero: the whole block.
            k.diag[at] = Matrix4::zeros();
            if at > 0 {
                k.upper[at - 1] = Matrix4::zeros();
            }
            if at + 1 < len {
                k.upper[at] = Matrix4::zeros();
            }
            assert!(
                !k.factor_into(&mut f),
                "{len} blocks with zero block {at} factorised"
            );
            assert!(!f.is_positive_definite());
            // Only coordinate `c` of block `at` decoupled and zero: rank 4·len − 1.
            let mut k = dominant(len, &mut rng, &signs);
            let c = at % 4;
            for i in 0..4 {
                k.diag[at][(c, i)] = 0.0;
                k.diag[at][(i, c)] = 0.0;
                if at > 0 {
                    k.upper[at - 1][(i, c)] = 0.0;
                }
                if at + 1 < len {
                    k.upper[at][(c, i)] = 0.0;
                }
            }
            assert_eq!(dense(&k).rank(1e-12), 4 * len - 1);
            assert!(
                !k.factor_into(&mut f),
                "{len} blocks with a zero row/column in block {at} factorised"
            );
        }
    }
}

/// `len` is clamped to the capacity and a zero-length matrix is harmless.
#[test]
fn sizes() {
    let k = BlockTridiag::<f64, CAP>::zeros(CAP + 5);
    assert_eq!(k.len, CAP);
    let empty = BlockTridiag::<f64, CAP>::zeros(0);
    let mut f = Factor::<f64, CAP>::new(0);
    assert!(empty.factor_into(&mut f));
    let mut x: Vec<Vector4<f64>> = Vec::new();
    f.solve_in_place(&mut x);
    let mut y: Vec<Vector4<f64>> = Vec::new();
    empty.mul_vec(&[], &mut y);
}
