//! Linearisation at a state: the system matrix, its eigenvalues and modes.

use crate::assembly::MbsSystem;
use dycurv_hybrid::EvalError;
use faer::{c64, Mat};

/// One eigenvalue of the linearised system with its modal data.
#[derive(Debug, Clone, PartialEq)]
pub struct Mode {
    /// Real part (1/s).
    pub re: f64,
    /// Imaginary part (rad/s).
    pub im: f64,
    /// Damped frequency `|im| / 2 pi` (Hz).
    pub frequency_hz: f64,
    /// Damping ratio `-re / |lambda|` (1 for a real negative eigenvalue; negative when unstable).
    pub damping_ratio: f64,
    /// State names with the largest share of the eigenvector (position-like components first),
    /// with their normalised magnitudes, largest first (at most 4).
    pub dominant: Vec<(String, f64)>,
    /// The (right) eigenvector, one complex component per ODE-form state (in the order of
    /// [`crate::Model::state_names`]; the first [`Linearisation::nq`] are the generalised
    /// coordinates), scaled to unit 2-norm. Its complex phase is arbitrary: compare
    /// eigenvectors by a phase-free measure such as [`mac`].
    pub vector: Vec<c64>,
}

/// Modal assurance criterion of two complex vectors, `|a^H b|^2 / ((a^H a) (b^H b))`: 1 when
/// one is a complex multiple of the other, 0 when they are orthogonal, in `[0, 1]` between
/// (Cauchy-Schwarz). Compares the common prefix when the lengths differ; 0 when either vector
/// is zero there.
pub fn mac(a: &[c64], b: &[c64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut dot = c64::new(0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        dot += x.conj() * y;
    }
    let aa: f64 = a.iter().map(|x| x.norm_sqr()).sum();
    let bb: f64 = b.iter().map(|x| x.norm_sqr()).sum();
    if aa > 0.0 && bb > 0.0 {
        (dot.norm_sqr() / (aa * bb)).min(1.0)
    } else {
        0.0
    }
}

/// The system matrix `A = df/dx` and its modes.
#[derive(Debug, Clone)]
pub struct Linearisation {
    /// System matrix.
    pub a: Mat<f64>,
    /// Modes, sorted by increasing damping ratio (least damped first).
    pub modes: Vec<Mode>,
    /// Number of generalised coordinates: the first `nq` components of each
    /// [`Mode::vector`] are the position-like ones.
    pub nq: usize,
}

/// Linearise the ODE form of `sys` at `(t, x)` by central differences
/// ([`MbsSystem::jacobian_central_at`]) and compute its modes.
pub fn linearise(sys: &mut MbsSystem, t: f64, x: &[f64]) -> Result<Linearisation, EvalError> {
    let a = sys.jacobian_central_at(t, x)?;
    let names = sys.model().state_names();
    let eig = a
        .eigen()
        .map_err(|e| EvalError::Fatal(format!("eigen-decomposition failed: {e:?}")))?;
    dycurv_hybrid::clear_upper_vector_state();
    let n = a.nrows();
    let s = eig.S();
    let u = eig.U();
    let mut modes = Vec::with_capacity(n);
    for k in 0..n {
        let l = s[k];
        let (re, im) = (l.re, l.im);
        let mag = (re * re + im * im).sqrt();
        let damping_ratio = if mag > 0.0 { -re / mag } else { 0.0 };
        let mut shares: Vec<(usize, f64)> = (0..n).map(|i| (i, u[(i, k)].norm())).collect();
        let total: f64 = shares
            .iter()
            .map(|(_, v)| v * v)
            .sum::<f64>()
            .sqrt()
            .max(f64::MIN_POSITIVE);
        shares.sort_by(|a, b| b.1.total_cmp(&a.1));
        let dominant = shares
            .iter()
            .take(4)
            .map(|(i, v)| (names[*i].clone(), v / total))
            .collect();
        let vector = (0..n).map(|i| u[(i, k)] / total).collect();
        modes.push(Mode {
            re,
            im,
            frequency_hz: im.abs() / (2.0 * std::f64::consts::PI),
            damping_ratio,
            dominant,
            vector,
        });
    }
    modes.sort_by(|a, b| a.damping_ratio.total_cmp(&b.damping_ratio));
    let nq = sys.model().nq();
    Ok(Linearisation { a, modes, nq })
}

/// Largest eigenvalue magnitude of a matrix (spectral radius).
pub fn spectral_radius(a: &Mat<f64>) -> Result<f64, EvalError> {
    let ev = a
        .eigenvalues()
        .map_err(|e| EvalError::Fatal(format!("eigenvalues failed: {e:?}")))?;
    Ok(ev
        .iter()
        .map(|l| (l.re * l.re + l.im * l.im).sqrt())
        .fold(0.0, f64::max))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(xs: &[(f64, f64)]) -> Vec<c64> {
        xs.iter().map(|&(re, im)| c64::new(re, im)).collect()
    }

    #[test]
    fn mac_is_one_for_a_complex_multiple_and_zero_for_orthogonal_vectors() {
        let a = v(&[(1.0, 0.5), (-0.3, 2.0), (0.0, -1.2), (4.0, 0.0)]);
        for s in [
            c64::new(0.3, -2.1),
            c64::new(-1e-3, 0.0),
            c64::new(0.0, 7.0),
        ] {
            let b: Vec<c64> = a.iter().map(|x| x * s).collect();
            assert!((mac(&a, &b) - 1.0).abs() < 1e-12, "{}", mac(&a, &b));
            assert!((mac(&b, &a) - 1.0).abs() < 1e-12);
        }
        // real-orthogonal, and complex-orthogonal though not real-orthogonal: (1, i) . (1, -i)
        // is 1 + conj(i) (-i) = 0
        let (e1, e2) = (v(&[(1.0, 0.0), (0.0, 0.0)]), v(&[(0.0, 0.0), (0.0, 3.0)]));
        assert_eq!(mac(&e1, &e2), 0.0);
        let (p, q) = (v(&[(1.0, 0.0), (0.0, 1.0)]), v(&[(1.0, 0.0), (0.0, -1.0)]));
        assert!(mac(&p, &q).abs() < 1e-15, "{}", mac(&p, &q));
        // 45 degrees: |1|^2 / (1 * 2)
        let r = v(&[(1.0, 0.0), (1.0, 0.0)]);
        assert!((mac(&e1, &r) - 0.5).abs() < 1e-15);
        // a zero vector matches nothing
        assert_eq!(mac(&e1, &v(&[(0.0, 0.0), (0.0, 0.0)])), 0.0);
    }
}
