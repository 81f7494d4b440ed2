//! Linearisation at a state: the system matrix, its eigenvalues and modes.

use crate::assembly::MbsSystem;
use dycurv_hybrid::EvalError;
use faer::Mat;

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
}

/// The system matrix `A = df/dx` and its modes.
#[derive(Debug, Clone)]
pub struct Linearisation {
    /// System matrix.
    pub a: Mat<f64>,
    /// Modes, sorted by increasing damping ratio (least damped first).
    pub modes: Vec<Mode>,
}

/// Linearise the ODE form of `sys` at `(t, x)` by forward differences and compute its modes.
pub fn linearise(sys: &mut MbsSystem, t: f64, x: &[f64]) -> Result<Linearisation, EvalError> {
    let a = sys.jacobian_at(t, x)?;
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
        modes.push(Mode {
            re,
            im,
            frequency_hz: im.abs() / (2.0 * std::f64::consts::PI),
            damping_ratio,
            dominant,
        });
    }
    modes.sort_by(|a, b| a.damping_ratio.total_cmp(&b.damping_ratio));
    Ok(Linearisation { a, modes })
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
