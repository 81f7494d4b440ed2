//! Set-up shared by the multibody integration tests (each test crate uses a part of it), and
//! by the tests of the core with the solvers in the top-level `tests/core_*.rs`.
#![allow(dead_code)]

use dycurv_multibody::elements::{ElementDef, SpringDamperDef};
use dycurv_multibody::{
    BodyDef, Dir, JacobianMode, MarkerDef, MbsSystem, ModelBuilder, Path, SpeedProfile,
    StraightPath,
};
use std::sync::Arc;

/// A body of `mass` (kg) with inertia 10 kg m^2 about every axis at station 0, height 0, with
/// the freedoms `dofs`, not spinning and not coupled.
pub fn body(name: &str, mass: f64, dofs: &[Dir]) -> BodyDef {
    BodyDef {
        name: name.into(),
        mass,
        inertia: [10.0, 10.0, 10.0],
        station: 0.0,
        height: 0.0,
        dofs: dofs.to_vec(),
        spin: false,
        couplings: vec![],
    }
}

/// A marker at `pos` (m) in body `b`'s frame.
pub fn marker(b: &str, pos: [f64; 3]) -> MarkerDef {
    MarkerDef {
        body: b.into(),
        pos,
    }
}

/// A linear spring-damper from `from` to `to` with stiffnesses `k` (N/m) and dampings `c`
/// (N s/m) along x, y, z, no preload and zero free length.
pub fn spring_damper(
    name: &str,
    from: MarkerDef,
    to: MarkerDef,
    k: [f64; 3],
    c: [f64; 3],
) -> ElementDef {
    ElementDef::SpringDamper(SpringDamperDef {
        name: name.into(),
        from,
        to,
        k,
        c,
        preload: [0.0; 3],
        d0: [0.0; 3],
    })
}

/// Curvature ramping linearly from 0 to `k1` over length `l` (a clothoid), closed form, with
/// a bank angle growing linearly at `bank_slope` (rad/m) from zero at `s = 0`.
pub struct Spiral {
    /// Curvature at `s = l` (1/m).
    pub k1: f64,
    /// Length of the ramp (m).
    pub l: f64,
    /// Bank slope (rad/m).
    pub bank_slope: f64,
}

impl Path for Spiral {
    fn heading(&self, s: f64) -> f64 {
        0.5 * self.k1 / self.l * s * s
    }
    fn heading_integral(&self, s: f64) -> f64 {
        self.k1 / (6.0 * self.l) * s * s * s
    }
    fn curvature(&self, s: f64) -> f64 {
        self.k1 * s / self.l
    }
    fn curvature_ds(&self, _s: f64) -> f64 {
        self.k1 / self.l
    }
    fn bank(&self, s: f64) -> f64 {
        self.bank_slope * s
    }
    fn bank_ds(&self, _s: f64) -> f64 {
        self.bank_slope
    }
    fn bank_ds2(&self, _s: f64) -> f64 {
        0.0
    }
}

/// A body on a lateral spring-damper to a fixed "ground" body.
pub fn oscillator(m: f64, k: f64, c: f64) -> MbsSystem {
    let mut b = ModelBuilder::new(Arc::new(StraightPath), SpeedProfile::Constant(0.0), 0.0);
    b.add_body(body("ground", 1.0, &[]));
    b.add_body(body("mass", m, &[Dir::Y]));
    let e = spring_damper(
        "spring",
        marker("ground", [0.0; 3]),
        marker("mass", [0.0; 3]),
        [0.0, k, 0.0],
        [0.0, c, 0.0],
    );
    let el = e.build(&b).unwrap();
    b.add_force(el);
    MbsSystem::new(b.build().unwrap(), JacobianMode::Dense)
}
