//! The load path both exact references follow (this planar one and [`crate::spatial`]): the
//! load factor `λ` goes from 0 to 1 with a secant predictor, the step doubling after each
//! accepted solve and halving after each rejected one.

/// Most load steps (accepted or not) of one load path.
const MAX_LOAD_STEPS: usize = 2000;
/// The smallest load step tried before giving up.
const MIN_LOAD_STEP: f64 = 1e-6;

/// Why a load path stopped short of full load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Stop {
    /// The step fell below [`MIN_LOAD_STEP`]: no acceptable root next to the path (for the
    /// planar reference, where it demands stable roots: a loss of stability or a fold).
    StepTooSmall {
        /// The last load factor solved.
        load_fraction: f64,
    },
    /// [`MAX_LOAD_STEPS`] tries did not reach full load.
    TooManySteps {
        /// The last load factor solved.
        load_fraction: f64,
    },
}

/// From the root `z` at `λ = 0` to full load: `solve(guess, λ)` returns the root at `λ` next
/// to `guess`, or `None` to reject the step. The first step is `1 / load_steps` (at least 1).
pub(crate) fn follow<Z: Clone + AsRef<[f64]> + AsMut<[f64]>>(
    mut z: Z,
    load_steps: usize,
    mut solve: impl FnMut(Z, f64) -> Option<Z>,
) -> Result<Z, Stop> {
    let mut lam = 0.0;
    let mut previous: Option<(f64, Z)> = None;
    let mut dl = 1.0 / load_steps as f64;
    for _ in 0..MAX_LOAD_STEPS {
        let target = (lam + dl).min(1.0);
        let mut guess = z.clone();
        if let Some((lp, zp)) = &previous {
            // Secant through the last two roots.
            let t = (target - lam) / (lam - lp);
            for (g, (a, b)) in guess
                .as_mut()
                .iter_mut()
                .zip(z.as_ref().iter().zip(zp.as_ref()))
            {
                *g = a + (a - b) * t;
            }
        }
        match solve(guess, target) {
            Some(root) => {
                previous = Some((lam, core::mem::replace(&mut z, root)));
                lam = target;
                if lam >= 1.0 {
                    return Ok(z);
                }
                dl *= 2.0;
            }
            None => {
                dl *= 0.5;
                if dl < MIN_LOAD_STEP {
                    return Err(Stop::StepTooSmall { load_fraction: lam });
                }
            }
        }
    }
    Err(Stop::TooManySteps { load_fraction: lam })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A root linear in the load, `z(λ) = (2λ, −λ)`: every step is accepted, the steps go
    /// 1/4, then doubled (to 3/4), then cut at full load; the secant guess is exact from the
    /// second step on.
    #[test]
    fn accepted_steps_double_and_the_secant_guess_is_exact_on_a_line() {
        let mut seen = Vec::new();
        let z = follow([0.0, 0.0], 4, |guess, load| {
            seen.push((load, guess));
            Some([2.0 * load, -load])
        });
        assert_eq!(z, Ok([2.0, -1.0]));
        let loads: Vec<f64> = seen.iter().map(|s| s.0).collect();
        assert_eq!(loads, [0.25, 0.75, 1.0]);
        assert_eq!(seen[0].1, [0.0, 0.0]);
        for (load, guess) in &seen[1..] {
            assert!((guess[0] - 2.0 * load).abs() < 1e-15 && (guess[1] + load).abs() < 1e-15);
        }
    }

    /// No root beyond `λ = 0.3`: the step halves down to 10⁻⁶ and the path reports the last
    /// load solved, within that step of 0.3.
    #[test]
    fn rejected_steps_halve_until_the_limit() {
        let z = follow(vec![0.0], 1, |_, load| (load <= 0.3).then(|| vec![load]));
        match z {
            Err(Stop::StepTooSmall { load_fraction }) => {
                assert!(
                    load_fraction <= 0.3 && load_fraction > 0.3 - 2e-6,
                    "{load_fraction}"
                )
            }
            other => panic!("{other:?}"),
        }
    }
}
