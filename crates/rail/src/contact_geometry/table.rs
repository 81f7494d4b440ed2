//! The computed geometry table: orchestration of the solves, flange-clearance detection, the
//! smooth branches, the equivalent conicity, the CSV writer, the plotting series and the cache.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::solver::{ContactPoint, MountedSide, Pair, Region, Side, Solution};
use super::spec::{GeometrySpec, NominalRadius};
use super::{ContactMode, GeometryError};
use crate::profile::{LengthUnit, Profile};

/// Version of the algorithm, part of the cache key (bump when results change).
pub const ALGORITHM_VERSION: &str = "dycurv-geometry-2";

/// One wheel in one row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SideRow {
    /// Number of contact points on this wheel (1 or 2).
    pub points: u8,
    /// The active contact point (global minimum of the gap).
    pub main: ContactPoint,
    /// The second contact point, when there is one.
    pub second: Option<ContactPoint>,
}

/// One row of the table (SI).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeometryRow {
    /// Lateral shift of the wheelset relative to the track (m, positive left).
    pub shift: f64,
    /// Roll angle of the wheelset relative to the track plane (rad, left side up).
    pub roll: f64,
    /// Vertical displacement of the wheelset centre from the centred position (m, up).
    pub z: f64,
    /// Left wheel.
    pub left: SideRow,
    /// Right wheel.
    pub right: SideRow,
}

/// One row of a smooth branch (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BranchRow {
    /// Left wheel contact.
    pub left: ContactPoint,
    /// Right wheel contact.
    pub right: ContactPoint,
    /// Roll (rad).
    pub roll: f64,
    /// Vertical displacement of the wheelset centre from the centred position (m).
    pub z: f64,
}

/// The single-point contact of one mode computed with each wheel restricted to the region of
/// that mode (tread or flange), on the uniform grid `shift = (k_first + i) · step`, as far as
/// the restricted contact stays inside its region: a genuine smooth continuation beyond the
/// flange clearance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Branch {
    /// Mode.
    pub mode: ContactMode,
    /// Grid index of the first row.
    pub k_first: i64,
    /// Grid step (m).
    pub step: f64,
    /// Rows.
    pub rows: Vec<BranchRow>,
}

impl Branch {
    /// Shift of row `i` (m).
    pub fn shift(&self, i: usize) -> f64 {
        (self.k_first + i as i64) as f64 * self.step
    }
}

/// The two-point contact configuration of one wheel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TwoPoint {
    /// Shift at which it occurs (m, signed: positive for the left wheel).
    pub shift: f64,
    /// Tread contact point.
    pub tread: ContactPoint,
    /// Flange contact point.
    pub flange: ContactPoint,
    /// Wheel coordinate separating the tread region (above) from the flange region (below).
    pub split: f64,
    /// Roll at the two-point configuration (rad).
    pub roll: f64,
    /// z at the two-point configuration (m).
    pub z: f64,
}

/// Equivalent conicity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Conicity {
    /// Amplitude ŷ (m).
    pub amplitude: f64,
    /// Equivalent conicity tan γe at the amplitude.
    pub equivalent: f64,
    /// Intercept of the regression (m): Δr offset of an asymmetric pair.
    pub intercept: f64,
    /// Linear (small-amplitude) conicity: half the least-squares slope of Δr over 9 shifts in
    /// ±min(step, ŷ/20) (a jump within that band would spoil it).
    pub linear: f64,
    /// The method, in words.
    pub method: String,
}

/// The computed contact geometry of a wheel/rail pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeometryTable {
    /// Name of the pair (from the spec).
    pub name: String,
    /// Unit used by [`GeometryTable::write_csv`] default and [`GeometryTable::series`].
    pub display_unit: LengthUnit,
    /// Rows: the uniform grid plus the exact two-point shifts, sorted by shift.
    pub rows: Vec<GeometryRow>,
    /// Left flange clearance (m): shift at which the left wheel has two-point contact; `None`
    /// for a single-point profile.
    pub flange_clearance_left: Option<f64>,
    /// Right flange clearance (m, positive magnitude: two-point contact at shift −value).
    pub flange_clearance_right: Option<f64>,
    /// Left tread-to-flange two-point configuration (defines the left flange clearance).
    pub two_point_left: Option<TwoPoint>,
    /// Right tread-to-flange two-point configuration.
    pub two_point_right: Option<TwoPoint>,
    /// Every two-point configuration of the left wheel for positive shifts (contact jumps),
    /// including tread-to-tread jumps; each also appears as a table row with two points.
    pub jumps_left: Vec<TwoPoint>,
    /// Every two-point configuration of the right wheel for negative shifts.
    pub jumps_right: Vec<TwoPoint>,
    /// Equivalent conicity.
    pub conicity: Conicity,
    /// Smooth branches (tread mode always; flange modes for two-point profiles).
    pub branches: Vec<Branch>,
    /// Tape-circle radii used (m), left and right.
    pub tape_radius: [f64; 2],
    /// Tape-circle offsets from the wheelset centre (m), left and right.
    pub tape_offset: [f64; 2],
    /// Axle height of the centred wheelset (m, above the rail tops).
    pub centred_axle_height: f64,
    /// Hash of the inputs (cache key).
    pub input_hash: String,
}

pub(super) fn geom_err(spec: &GeometrySpec, e: impl std::fmt::Display) -> GeometryError {
    GeometryError::Solve {
        path: spec.path.clone(),
        message: e.to_string(),
    }
}

pub(super) fn build_pair(spec: &GeometrySpec, r_l: f64, r_r: f64) -> Result<Pair, GeometryError> {
    let n = spec.file.numerics;
    let mount =
        |side: Side, s: &super::spec::SideSpec, r: f64| -> Result<MountedSide, GeometryError> {
            MountedSide::new(
                side,
                &s.wheel,
                r,
                s.tape_offset,
                &s.rail,
                spec.inclination,
                spec.gauge,
                spec.gauge_height,
                n.sample_step,
            )
            .map_err(|e| GeometryError::Mount {
                path: spec.path.clone(),
                side: side.name(),
                message: e.to_string(),
            })
        };
    Ok(Pair {
        left: mount(Side::Left, &spec.left, r_l)?,
        right: mount(Side::Right, &spec.right, r_r)?,
        point_tol: n.second_point_tolerance,
        hump_tol: n.hump_tolerance,
    })
}

fn radius_value(r: NominalRadius) -> f64 {
    match r {
        NominalRadius::TapeCircle(v) | NominalRadius::CentredRollingRadius(v) => v,
    }
}

/// Computes the geometry table of a spec.
pub fn compute(spec: &GeometrySpec) -> Result<GeometryTable, GeometryError> {
    let mut r_l = radius_value(spec.left.radius);
    let mut r_r = radius_value(spec.right.radius);
    let mut pair = build_pair(spec, r_l, r_r)?;
    let all = Region::ALL;
    // Centred rolling radius: adjust the tape radii.
    for _ in 0..30 {
        let s0 = pair
            .solve(0.0, all, all, 0.0)
            .map_err(|e| geom_err(spec, e))?;
        let mut change = 0.0f64;
        if let NominalRadius::CentredRollingRadius(t) = spec.left.radius {
            let d = t - s0.left.contact.r;
            r_l += d;
            change = change.max(d.abs());
        }
        if let NominalRadius::CentredRollingRadius(t) = spec.right.radius {
            let d = t - s0.right.contact.r;
            r_r += d;
            change = change.max(d.abs());
        }
        if change == 0.0 {
            break;
        }
        pair = build_pair(spec, r_l, r_r)?;
        if change < 1e-13 {
            break;
        }
    }
    let h = spec.step;
    let centred = pair
        .solve(0.0, all, all, 0.0)
        .map_err(|e| geom_err(spec, e))?;
    let zc0 = centred.zc;

    // Full solutions on the grid, marching out from zero.
    let nk = (spec.k_max - spec.k_min + 1) as usize;
    let mut full: Vec<Option<Solution>> = vec![None; nk];
    let idx = |k: i64| (k - spec.k_min) as usize;
    for dir in [1i64, -1] {
        let mut phi = 0.0;
        let mut k = 0i64;
        loop {
            if k > spec.k_max || k < spec.k_min {
                break;
            }
            let y = k as f64 * h;
            let sol = pair
                .solve(y, all, all, phi)
                .map_err(|e| geom_err(spec, e))?;
            for (side, s) in [("left", &sol.left), ("right", &sol.right)] {
                if s.at_boundary {
                    return Err(GeometryError::ContactAtEdge {
                        path: spec.path.clone(),
                        shift: y,
                        side,
                        y_wheel: s.contact.y_wheel,
                    });
                }
            }
            phi = sol.phi;
            full[idx(k)] = Some(sol);
            k += dir;
        }
    }
    let get = |k: i64| full[idx(k)].as_ref().expect("all grid rows solved");

    // Two-point detection: every jump of the active contact; the outermost one (the last met
    // marching towards the flange) is the tread-to-flange two-point contact that defines the
    // flange clearance and splits the wheel into tread and flange regions.
    let jumps_l = detect_jumps(
        &pair,
        spec,
        Side::Left,
        (0..spec.k_max).map(|k| (get(k), get(k + 1))).collect(),
    )?;
    let jumps_r = detect_jumps(
        &pair,
        spec,
        Side::Right,
        (spec.k_min + 1..=0)
            .rev()
            .map(|k| (get(k), get(k - 1)))
            .collect(),
    )?;
    let to_tp = |(s, tr, fl, split): &Jump| TwoPoint {
        shift: s.y,
        tread: *tr,
        flange: *fl,
        split: *split,
        roll: s.phi,
        z: s.zc - zc0,
    };
    let flange_jump = |js: &[Jump]| js.last().map(to_tp);
    let tp_left = flange_jump(&jumps_l);
    let tp_right = flange_jump(&jumps_r);

    // Branches.
    let tread_l = tp_left
        .map(|t| Region {
            lo: t.split,
            hi: f64::INFINITY,
        })
        .unwrap_or(all);
    let tread_r = tp_right
        .map(|t| Region {
            lo: t.split,
            hi: f64::INFINITY,
        })
        .unwrap_or(all);
    let mut branches = Vec::new();
    let phi_at = |k: i64| get(k.clamp(spec.k_min, spec.k_max)).phi;
    branches.push(march_branch(
        &pair,
        spec,
        ContactMode::Tread,
        tread_l,
        tread_r,
        0,
        phi_at(0),
        zc0,
    )?);
    if let Some(t) = tp_left {
        let k0 = ((t.shift / h).round() as i64).clamp(spec.k_min, spec.k_max);
        let fl = Region {
            lo: f64::NEG_INFINITY,
            hi: t.split,
        };
        branches.push(march_branch(
            &pair,
            spec,
            ContactMode::LeftFlange,
            fl,
            tread_r,
            k0,
            t.roll,
            zc0,
        )?);
    }
    if let Some(t) = tp_right {
        let k0 = ((t.shift / h).round() as i64).clamp(spec.k_min, spec.k_max);
        let fr = Region {
            lo: f64::NEG_INFINITY,
            hi: t.split,
        };
        branches.push(march_branch(
            &pair,
            spec,
            ContactMode::RightFlange,
            tread_l,
            fr,
            k0,
            t.roll,
            zc0,
        )?);
    }

    // Equivalent conicity.
    let conicity = equivalent_conicity(&pair, spec, &phi_at)?;

    // Table rows.
    let side_row = |s: &super::solver::SideSolution| SideRow {
        points: if s.second.is_some() { 2 } else { 1 },
        main: s.contact,
        second: s.second,
    };
    let mut rows: Vec<GeometryRow> = (spec.k_min..=spec.k_max)
        .map(|k| {
            let s = get(k);
            GeometryRow {
                shift: s.y,
                roll: s.phi,
                z: s.zc - zc0,
                left: side_row(&s.left),
                right: side_row(&s.right),
            }
        })
        .collect();
    for t in jumps_l.iter().chain(jumps_r.iter()) {
        let s = &t.0;
        rows.push(GeometryRow {
            shift: s.y,
            roll: s.phi,
            z: s.zc - zc0,
            left: side_row(&s.left),
            right: side_row(&s.right),
        });
    }
    rows.sort_by(|a, b| {
        a.shift
            .partial_cmp(&b.shift)
            .unwrap_or(std::cmp::Ordering::Equal)
    });

    Ok(GeometryTable {
        name: spec.file.name.clone(),
        display_unit: spec.display_unit(),
        rows,
        flange_clearance_left: tp_left.map(|t| t.shift),
        flange_clearance_right: tp_right.map(|t| -t.shift),
        two_point_left: tp_left,
        two_point_right: tp_right,
        jumps_left: jumps_l.iter().map(to_tp).collect(),
        jumps_right: jumps_r.iter().map(to_tp).collect(),
        conicity,
        branches,
        tape_radius: [r_l, r_r],
        tape_offset: [spec.left.tape_offset, spec.right.tape_offset],
        centred_axle_height: zc0,
        input_hash: input_hash(spec),
    })
}

/// A two-point configuration found by [`detect_jumps`]: solution, tread-side point, flange-side
/// point, split coordinate.
type Jump = (Solution, ContactPoint, ContactPoint, f64);

/// Finds every switch of the active contact of `side` between two distinct minima along the
/// given consecutive row pairs (marching away from zero towards that wheel's flange), and
/// isolates each shift by bisection.
fn detect_jumps(
    pair: &Pair,
    spec: &GeometrySpec,
    side: Side,
    steps: Vec<(&Solution, &Solution)>,
) -> Result<Vec<Jump>, GeometryError> {
    let pick = |s: &Solution| -> super::solver::SideSolution {
        match side {
            Side::Left => s.left.clone(),
            Side::Right => s.right.clone(),
        }
    };
    let mut out = Vec::new();
    for (a, b) in steps {
        let sa = pick(a);
        let sb = pick(b);
        if sa.minima.len() < 2 {
            continue;
        }
        let y_new = sb.contact.y_wheel;
        let y_old = sa.contact.y_wheel;
        let (j, d) = sa
            .minima
            .iter()
            .enumerate()
            .map(|(j, m)| (j, (m.0 - y_new).abs()))
            .min_by(|p, q| p.1.partial_cmp(&q.1).unwrap_or(std::cmp::Ordering::Equal))
            .expect("at least two minima");
        if j == 0 || d >= (y_old - y_new).abs() {
            continue;
        }
        let y_cand = sa.minima[j].0;
        // Bisection on the shift: `lo` keeps the old contact active, `hi` the new one.
        let (mut lo, mut hi) = (a.y, b.y);
        let mut phi = a.phi;
        let mut best: Option<Solution> = None;
        for _ in 0..200 {
            if (hi - lo).abs() < 1e-13 {
                break;
            }
            let mid = 0.5 * (lo + hi);
            let s = pair
                .solve(mid, Region::ALL, Region::ALL, phi)
                .map_err(|e| geom_err(spec, e))?;
            phi = s.phi;
            let yw = pick(&s).contact.y_wheel;
            if (yw - y_cand).abs() < (yw - y_old).abs() {
                hi = mid;
                best = Some(s);
            } else {
                lo = mid;
            }
        }
        let sol = match best {
            Some(s) if s.y == hi => s,
            _ => pair
                .solve(hi, Region::ALL, Region::ALL, phi)
                .map_err(|e| geom_err(spec, e))?,
        };
        let ss = pick(&sol);
        let ms = match side {
            Side::Left => &pair.left,
            Side::Right => &pair.right,
        };
        let main = ss.contact;
        let other = match ss.second {
            Some(p) => p,
            None => {
                // the old contact's minimum, just above the gap tolerance at `hi`: its full
                // geometry from the same shift solved on its own side of the hump (copying the
                // active point would report the active point's radius and angle for it)
                let (yw, _) = ss
                    .minima
                    .iter()
                    .skip(1)
                    .min_by(|p, q| {
                        (p.0 - y_old)
                            .abs()
                            .partial_cmp(&(q.0 - y_old).abs())
                            .unwrap_or(std::cmp::Ordering::Equal)
                    })
                    .copied()
                    .ok_or_else(|| geom_err(spec, "two-point contact lost in the bisection"))?;
                let (upper, lower) = if main.y_wheel > yw {
                    (main.y_wheel, yw)
                } else {
                    (yw, main.y_wheel)
                };
                let hump = ss.hump_location(upper, lower, ms.samples());
                let own = if yw > hump {
                    Region {
                        lo: hump,
                        hi: f64::INFINITY,
                    }
                } else {
                    Region {
                        lo: f64::NEG_INFINITY,
                        hi: hump,
                    }
                };
                let (rl, rr) = match side {
                    Side::Left => (own, Region::ALL),
                    Side::Right => (Region::ALL, own),
                };
                let s2 = pair.solve(hi, rl, rr, phi).map_err(|e| geom_err(spec, e))?;
                pick(&s2).contact
            }
        };
        let (tread, flange) = if main.y_wheel > other.y_wheel {
            (main, other)
        } else {
            (other, main)
        };
        let split = ss.hump_location(tread.y_wheel, flange.y_wheel, ms.samples());
        out.push((sol, tread, flange, split));
    }
    Ok(out)
}

#[allow(clippy::too_many_arguments)]
fn march_branch(
    pair: &Pair,
    spec: &GeometrySpec,
    mode: ContactMode,
    reg_l: Region,
    reg_r: Region,
    k0: i64,
    phi0: f64,
    zc0: f64,
) -> Result<Branch, GeometryError> {
    let h = spec.step;
    let row = |s: &Solution| BranchRow {
        left: s.left.contact,
        right: s.right.contact,
        roll: s.phi,
        z: s.zc - zc0,
    };
    let valid = |s: &Solution| !s.left.at_boundary && !s.right.at_boundary;
    let first = pair
        .solve(k0 as f64 * h, reg_l, reg_r, phi0)
        .map_err(|e| geom_err(spec, e))?;
    if !valid(&first) {
        return Err(geom_err(
            spec,
            format!(
                "{mode:?} branch: contact on a region boundary at its starting shift {} m",
                first.y
            ),
        ));
    }
    let mut up: Vec<BranchRow> = Vec::new();
    let mut down: Vec<BranchRow> = Vec::new();
    for (dir, out) in [(1i64, &mut up), (-1i64, &mut down)] {
        let mut phi = first.phi;
        let mut k = k0 + dir;
        while k >= spec.k_min && k <= spec.k_max {
            match pair.solve(k as f64 * h, reg_l, reg_r, phi) {
                Ok(s) if valid(&s) => {
                    phi = s.phi;
                    out.push(row(&s));
                }
                _ => break,
            }
            k += dir;
        }
    }
    let k_first = k0 - down.len() as i64;
    let mut rows: Vec<BranchRow> = down.into_iter().rev().collect();
    rows.push(row(&first));
    rows.extend(up);
    Ok(Branch {
        mode,
        k_first,
        step: h,
        rows,
    })
}

/// Number of sample points of the conicity regression.
pub const CONICITY_SAMPLES: usize = super::conicity::CONICITY_SAMPLES;

fn equivalent_conicity(
    pair: &Pair,
    spec: &GeometrySpec,
    phi_at: &dyn Fn(i64) -> f64,
) -> Result<Conicity, GeometryError> {
    let amp = spec.conicity_amplitude;
    let (equivalent, intercept) =
        super::conicity::regression(pair, spec, amp, &|y| phi_at((y / spec.step).round() as i64))?;
    // Linear conicity: least-squares slope of Δr over 9 points in ±eps.
    let eps = (spec.step).min(amp / 20.0);
    let mut sxy = 0.0;
    let mut sxx2 = 0.0;
    for j in -4i32..=4 {
        let y = eps * j as f64 / 4.0;
        let s = pair
            .solve(y, Region::ALL, Region::ALL, phi_at(0))
            .map_err(|e| geom_err(spec, e))?;
        sxy += y * (s.left.contact.r - s.right.contact.r);
        sxx2 += y * y;
    }
    Ok(Conicity {
        amplitude: amp,
        equivalent,
        intercept,
        linear: sxy / sxx2 / 2.0,
        method: format!("{}, ŷ = {amp} m", super::conicity::method_text()),
    })
}

fn hash_profile(h: &mut Sha256, p: &Profile) {
    h.update(p.name().as_bytes());
    h.update([0u8]);
    for (y, z) in p.points() {
        h.update(y.to_le_bytes());
        h.update(z.to_le_bytes());
    }
    if let Some(fb) = p.flange_back() {
        h.update(fb.to_le_bytes());
    }
}

/// SHA-256 of the algorithm version, the spec and the profiles' points.
pub fn input_hash(spec: &GeometrySpec) -> String {
    let mut h = Sha256::new();
    h.update(ALGORITHM_VERSION.as_bytes());
    h.update(ron::to_string(&spec.file).unwrap_or_default().as_bytes());
    for s in [&spec.left, &spec.right] {
        hash_profile(&mut h, &s.wheel);
        hash_profile(&mut h, &s.rail);
        h.update(s.tape_offset.to_le_bytes());
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Where the cache file for a spec lives in `dir`.
pub fn cache_path(spec: &GeometrySpec, dir: &Path) -> PathBuf {
    let hash = input_hash(spec);
    dir.join(format!("geometry-cache-{}.json", &hash[..16]))
}

/// Whether [`compute_cached`] computed or read the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CacheStatus {
    /// Read from the cache file.
    Hit,
    /// Computed (and written to the cache file).
    Computed,
}

/// Computes the table, or reads it from `cache_dir` when a cache file with the same input hash
/// exists; writes the cache after computing.
pub fn compute_cached(
    spec: &GeometrySpec,
    cache_dir: &Path,
) -> Result<(GeometryTable, CacheStatus), GeometryError> {
    let path = cache_path(spec, cache_dir);
    let hash = input_hash(spec);
    if let Ok(text) = std::fs::read_to_string(&path) {
        if let Ok(t) = serde_json::from_str::<GeometryTable>(&text) {
            if t.input_hash == hash {
                return Ok((t, CacheStatus::Hit));
            }
        }
    }
    let t = compute(spec)?;
    write_cache(&t, &path, cache_dir, "table")?;
    Ok((t, CacheStatus::Computed))
}

/// Write `value` as JSON to the cache file `path` in `cache_dir` (created if missing), under
/// a name of its own first and renamed into place, so that runs in parallel (a batch, or
/// processes sharing the cache) never read a half-written file; `what` names it in errors.
pub(crate) fn write_cache<T: Serialize>(
    value: &T,
    path: &Path,
    cache_dir: &Path,
    what: &str,
) -> Result<(), GeometryError> {
    let json = serde_json::to_string(value).map_err(|e| GeometryError::Solve {
        path: path.to_path_buf(),
        message: format!("cannot serialise the {what}: {e}"),
    })?;
    write_cache_bytes(json.as_bytes(), path, cache_dir)
}

/// [`write_cache`] for bytes already encoded.
pub(crate) fn write_cache_bytes(
    bytes: &[u8],
    path: &Path,
    cache_dir: &Path,
) -> Result<(), GeometryError> {
    std::fs::create_dir_all(cache_dir).map_err(|error| GeometryError::Io {
        path: cache_dir.to_path_buf(),
        error,
    })?;
    let tmp = path.with_extension(format!(
        "{}.{}-{:?}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("cache"),
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::write(&tmp, bytes).map_err(|error| GeometryError::Io {
        path: tmp.clone(),
        error,
    })?;
    std::fs::rename(&tmp, path).map_err(|error| GeometryError::Io {
        path: path.to_path_buf(),
        error,
    })
}

/// Column names of the CSV file, in order.
pub const CSV_COLUMNS: [&str; 30] = [
    "shift",
    "r_left",
    "r_right",
    "delta_r",
    "delta_left",
    "delta_right",
    "roll",
    "z",
    "points_left",
    "points_right",
    "y_contact_rail_left",
    "y_contact_rail_right",
    "y_contact_wheel_left",
    "y_contact_wheel_right",
    "y_left",
    "y_right",
    "z_left",
    "z_right",
    "r_left_2",
    "r_right_2",
    "delta_left_2",
    "delta_right_2",
    "y_contact_rail_left_2",
    "y_contact_rail_right_2",
    "y_contact_wheel_left_2",
    "y_contact_wheel_right_2",
    "y_left_2",
    "y_right_2",
    "z_left_2",
    "z_right_2",
];

impl GeometryTable {
    /// Writes `geometry.csv`-style output: one row per shift, lengths in `unit`, angles in rad;
    /// the `_2` columns (second contact point) are empty where there is none.
    pub fn write_csv(&self, path: impl AsRef<Path>, unit: LengthUnit) -> Result<(), GeometryError> {
        let path = path.as_ref();
        let io = |e: csv::Error| GeometryError::Csv {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let mut w = csv::Writer::from_path(path).map_err(io)?;
        w.write_record(CSV_COLUMNS).map_err(io)?;
        let l = |v: f64| format!("{:.10}", unit.from_si(v));
        let a = |v: f64| format!("{v:.12}");
        for row in &self.rows {
            let (ml, mr) = (&row.left.main, &row.right.main);
            let mut rec: Vec<String> = vec![
                l(row.shift),
                l(ml.r),
                l(mr.r),
                l(ml.r - mr.r),
                a(ml.delta),
                a(mr.delta),
                a(row.roll),
                l(row.z),
                row.left.points.to_string(),
                row.right.points.to_string(),
                l(ml.y_rail),
                l(mr.y_rail),
                l(ml.y_wheel),
                l(mr.y_wheel),
                l(ml.y),
                l(mr.y),
                l(ml.z),
                l(mr.z),
            ];
            let second = |p: &Option<ContactPoint>, f: &dyn Fn(&ContactPoint) -> String| {
                p.as_ref().map(f).unwrap_or_default()
            };
            let (sl, sr) = (&row.left.second, &row.right.second);
            rec.push(second(sl, &|p| l(p.r)));
            rec.push(second(sr, &|p| l(p.r)));
            rec.push(second(sl, &|p| a(p.delta)));
            rec.push(second(sr, &|p| a(p.delta)));
            rec.push(second(sl, &|p| l(p.y_rail)));
            rec.push(second(sr, &|p| l(p.y_rail)));
            rec.push(second(sl, &|p| l(p.y_wheel)));
            rec.push(second(sr, &|p| l(p.y_wheel)));
            rec.push(second(sl, &|p| l(p.y)));
            rec.push(second(sr, &|p| l(p.y)));
            rec.push(second(sl, &|p| l(p.z)));
            rec.push(second(sr, &|p| l(p.z)));
            w.write_record(&rec).map_err(io)?;
        }
        w.flush().map_err(|error| GeometryError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Ok(())
    }

    /// Plotting series `(name, unit, values)` for every complete column (lengths in the display
    /// unit, angles in rad, point counts dimensionless): shift, r_left, r_right, delta_r,
    /// delta_left, delta_right, roll, z, points_left, points_right, y_contact_rail_left/right,
    /// y_contact_wheel_left/right. Second-point data are in [`GeometryTable::second_point_series`].
    pub fn series(&self) -> Vec<(String, String, Vec<f64>)> {
        let u = self.display_unit;
        let un = u.name().to_string();
        let col =
            |f: &dyn Fn(&GeometryRow) -> f64| -> Vec<f64> { self.rows.iter().map(f).collect() };
        let len = |f: &dyn Fn(&GeometryRow) -> f64| -> Vec<f64> {
            self.rows.iter().map(|r| u.from_si(f(r))).collect()
        };
        vec![
            ("shift".into(), un.clone(), len(&|r| r.shift)),
            ("r_left".into(), un.clone(), len(&|r| r.left.main.r)),
            ("r_right".into(), un.clone(), len(&|r| r.right.main.r)),
            (
                "delta_r".into(),
                un.clone(),
                len(&|r| r.left.main.r - r.right.main.r),
            ),
            (
                "delta_left".into(),
                "rad".into(),
                col(&|r| r.left.main.delta),
            ),
            (
                "delta_right".into(),
                "rad".into(),
                col(&|r| r.right.main.delta),
            ),
            ("roll".into(), "rad".into(), col(&|r| r.roll)),
            ("z".into(), un.clone(), len(&|r| r.z)),
            (
                "points_left".into(),
                "1".into(),
                col(&|r| r.left.points as f64),
            ),
            (
                "points_right".into(),
                "1".into(),
                col(&|r| r.right.points as f64),
            ),
            (
                "y_contact_rail_left".into(),
                un.clone(),
                len(&|r| r.left.main.y_rail),
            ),
            (
                "y_contact_rail_right".into(),
                un.clone(),
                len(&|r| r.right.main.y_rail),
            ),
            (
                "y_contact_wheel_left".into(),
                un.clone(),
                len(&|r| r.left.main.y_wheel),
            ),
            (
                "y_contact_wheel_right".into(),
                un,
                len(&|r| r.right.main.y_wheel),
            ),
        ]
    }

    /// Second contact points as `(shift, r, delta)` in the display unit (rad), for `side`.
    pub fn second_point_series(&self, side: Side) -> Vec<(f64, f64, f64)> {
        let u = self.display_unit;
        self.rows
            .iter()
            .filter_map(|r| {
                let s = match side {
                    Side::Left => &r.left.second,
                    Side::Right => &r.right.second,
                };
                s.map(|p| (u.from_si(r.shift), u.from_si(p.r), p.delta))
            })
            .collect()
    }

    /// The branch of a mode, if computed.
    pub fn branch(&self, mode: ContactMode) -> Option<&Branch> {
        self.branches.iter().find(|b| b.mode == mode)
    }

    /// The row at the grid shift nearest to `shift` (m).
    pub fn row_near(&self, shift: f64) -> &GeometryRow {
        self.rows
            .iter()
            .min_by(|a, b| {
                (a.shift - shift)
                    .abs()
                    .partial_cmp(&(b.shift - shift).abs())
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .expect("a table has rows")
    }
}
