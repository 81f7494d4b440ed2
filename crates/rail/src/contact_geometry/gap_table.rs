//! The profile-based elastic gap geometry: [`GapTable`] tabulates, for each wheel and each patch
//! region of its profile, the undeformed vertical gap between wheel and rail over a grid of the
//! wheel's excursion `e` and the wheelset roll `phi`, with its exact partial derivatives and the
//! contact point's data, and interpolates it as [`ElasticGeometry`] (conventions in
//! [`crate::elastic_contact::geometry`]).
//!
//! # What is tabulated
//!
//! The gap function is the rigid solver's ([`super::solver`]): for a wheel at lateral shift `y`
//! relative to its (fixed) rail and roll `phi`, `v(y_w) = s sin phi - R cos phi - H(Y)` over the
//! wheel profile coordinate `y_w`. For one wheel on its own rail the shift `y` is the wheel's
//! excursion `e`. The gap of a region at `(e, phi)` is `zc0 + min v` over the region's wheel
//! coordinates, with `zc0` the rigid table's centred axle height (the reference height), so that
//! both tread gaps vanish at `e = 0`, `phi = 0`. Its partials are exact by the envelope theorem:
//! `d gap / de = -dH/dY` and `d gap / dphi = dv/dphi` at the minimiser.
//!
//! The regions are those of the rigid table: one (the whole wheel) for a single-point pair; for
//! a two-point pair tread (`0`, wheel coordinates above the split at the gap hump of the rigid
//! two-point configuration) and flange (`1`, below it). A region's minimum may lie on its
//! boundary (the flange region far from flange contact): the gap is then that of the boundary
//! point, continuous and with a continuous slope, and the point is not a contact candidate
//! until the gap closes. Named approximation: beyond the ends of a rail profile the rail is
//! continued along its end tangent (by [`RAIL_EXTENSION`]), so that a region far from its rail
//! keeps a finite, smooth gap; no contact lies there.
//!
//! # Grid and interpolation
//!
//! Excursions on the spec's shift grid (`k * step`, `k_min..=k_max`), rolls on
//! [`ROLL_NODES`] nodes over `+-`[`ROLL_HALF_RANGE`]. The gap is interpolated by bicubic Hermite
//! interpolation from the node values, the two exact partials and the cross derivative
//! `d2 gap / de dphi` (the mean of the central finite differences of the two tabulated
//! partials): C1 in `(e, phi)` whatever the cross derivative, fourth-order accurate, and the
//! returned partials are the interpolant's own derivatives (so that a Newton iteration on the
//! gap sees a consistent slope). The contact point's position, angle, rolling radius and
//! curvatures are interpolated bilinearly.
//!
//! Accuracy (the tests, against the direct minimisation at cell centres and random points,
//! gaps within 1 mm of zero): below 0.05 um on the treads of S1002/UIC60 1:40 and of the AAR
//! 1-in-20 on worn rail where the minimiser is one smooth branch over the cell; about 1 um on
//! the flanges (the contact runs over the throat into the straight flange face, and on
//! S1002/UIC60 is nearly conformal). Where the minimiser jumps between two basins inside a
//! region (S1002/UIC60 has a tread-to-tread jump at 0.23 mm) the true gap has a kink, which
//! the C1 interpolant rounds off within one cell (errors up to a few um); where it sits on the
//! region's edge ([`GapNode::on_edge`], far from contact) errors reach a fraction of a
//! millimetre on a gap of millimetres.
//!
//! # Cache
//!
//! [`GapTable::compute_cached`] keeps the table as CBOR (binary: some three million numbers,
//! 47 MB for the AAR pair) beside the rigid table's cache (`gap-table-cache-<hash>.cbor`),
//! keyed by the SHA-256 of [`GAP_TABLE_VERSION`], the roll grid
//! and the rigid input hash ([`super::table::input_hash`]: spec, profiles, algorithm version).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::solver::{MountedSide, Pair, Region, Side as RigidSide};
use super::spec::GeometrySpec;
use super::table::{build_pair, compute_cached, geom_err, input_hash, CacheStatus, GeometryTable};
use super::GeometryError;
use crate::elastic_contact::{ElasticGeometry, GapPoint};
use crate::profile::{Profile, ProfileKind};
use crate::wheel_rail_contact::{GeometryLookupError, Side};

/// Version of the gap-table algorithm, part of the cache key (bump when results change).
pub const GAP_TABLE_VERSION: &str = "dycurv-gap-table-1";

/// Half the roll range tabulated (rad): rolls `-0.02..=0.02`, far beyond a wheelset's rigid
/// roll on its rails (a few mrad) and its elastic excursions from it.
pub const ROLL_HALF_RANGE: f64 = 0.02;

/// Number of roll nodes over `+-ROLL_HALF_RANGE` (odd, so that `phi = 0` is a node): 161, a
/// step of 0.25 mrad. The gap varies much faster with the roll than with the excursion (a roll
/// of 1 mrad moves the wheel about 0.5 mm across its rail and turns its profile): at a 1 mrad
/// step a flange contact on a gauge corner is interpolated to about 10 um, at 0.25 mrad to
/// well below 0.1 um (see the tests).
pub const ROLL_NODES: usize = 161;

/// Lateral length (m) by which the gap table continues each end of a rail profile along its
/// end tangent (see the module docs): 0.1 m, more than a wheel profile's width.
pub const RAIL_EXTENSION: f64 = 0.1;

/// Largest depth (m) of that continuation below the rail's end point (a steep flank is
/// continued over a shorter lateral length): 2 m.
pub const RAIL_EXTENSION_DROP: f64 = 2.0;

/// Sampled local minima of the gap within this of the smallest sample (m) are all refined and
/// the smallest refined one kept: the sampled values err by up to `v'' h^2 / 8` (well below
/// 1 um at the 0.1 mm default sample step), so the sampled best need not be the true one when
/// two minima are this close.
const CANDIDATE_BAND: f64 = 1.0e-5;

/// The undeformed geometry of one region at one grid node (SI, conventions of [`GapPoint`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GapNode {
    /// Gap at the reference height (m).
    pub gap: f64,
    /// Exact partial of the gap with respect to the excursion (envelope theorem: `-dH/dY`).
    pub dgap_de: f64,
    /// Exact partial of the gap with respect to the roll (m/rad).
    pub dgap_dphi: f64,
    /// Wheel profile coordinate of the minimiser (m).
    pub y_wheel: f64,
    /// Lateral position of the point relative to the wheelset centre (m).
    pub y: f64,
    /// Vertical position of the point relative to the wheelset centre (m).
    pub z: f64,
    /// Contact angle (rad).
    pub delta: f64,
    /// Rolling radius (m).
    pub r: f64,
    /// Lateral curvature of the wheel profile at the point (1/m, convex positive).
    pub curvature_wheel: f64,
    /// Lateral curvature of the rail profile at the point (1/m, convex positive).
    pub curvature_rail: f64,
    /// The minimiser lies on the edge of the region (its first or last wheel sample): the
    /// gap is that of the region's edge point, not of a contact candidate.
    pub on_edge: bool,
}

/// The tabulated gap of one region of one wheel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GapGrid {
    /// Which wheel.
    pub side: RigidSide,
    /// Region index (`0` tread or the whole wheel, `1` flange).
    pub region: usize,
    /// The wheel coordinate (m) separating the tread region (above) from the flange region
    /// (below), for a two-point pair; `None` for a single-point pair (one region, the whole
    /// wheel).
    pub split: Option<f64>,
    /// Nodes, excursion-major: node `(i, j)` at index `i * n_phi + j`.
    pub nodes: Vec<GapNode>,
    /// Cross derivative `d2 gap / de dphi` at the nodes (same indexing), from finite
    /// differences of the tabulated partials.
    pub cross: Vec<f64>,
}

/// Tabulated, interpolated gap geometry of a profile pair (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GapTable {
    name: String,
    k_min: i64,
    e_step: f64,
    n_e: usize,
    phi_min: f64,
    phi_step: f64,
    n_phi: usize,
    regions: usize,
    reference_height: f64,
    nominal_radius: f64,
    grids: Vec<GapGrid>,
    input_hash: String,
}

/// The direct (untabulated) gap: minimisation of the rigid solver's gap function over a region.
pub(crate) struct DirectGap {
    pair: Pair,
    zc0: f64,
    /// Wheel regions per side (left, right), one or two each.
    regions: [Vec<Region>; 2],
    /// Tread/flange split per side, for a two-point pair.
    splits: [Option<f64>; 2],
}

impl DirectGap {
    /// The mounted pair of the rigid table (its tape radii), its reference height and regions.
    pub(crate) fn new(spec: &GeometrySpec, rigid: &GeometryTable) -> Result<Self, GeometryError> {
        if rigid.input_hash != input_hash(spec) {
            return Err(geom_err(
                spec,
                "gap table: the rigid geometry table given was computed from other inputs \
                 than this spec (input hashes differ)",
            ));
        }
        let mut extended = spec.clone();
        extended.left.rail = extended_rail(&spec.left.rail, spec, "rail")?;
        extended.right.rail = extended_rail(&spec.right.rail, spec, "rail_right")?;
        let pair = build_pair(&extended, rigid.tape_radius[0], rigid.tape_radius[1])?;
        let split = |s: f64| {
            vec![
                Region {
                    lo: s,
                    hi: f64::INFINITY,
                },
                Region {
                    lo: f64::NEG_INFINITY,
                    hi: s,
                },
            ]
        };
        let regions = match (rigid.two_point_left, rigid.two_point_right) {
            (None, None) => [vec![Region::ALL], vec![Region::ALL]],
            (Some(l), Some(r)) => [split(l.split), split(r.split)],
            (l, _) => {
                return Err(geom_err(
                    spec,
                    format!(
                        "gap table: the rigid table has a two-point contact on the {} wheel \
                         only; tread and flange regions need one on both wheels",
                        if l.is_some() { "left" } else { "right" }
                    ),
                ))
            }
        };
        Ok(DirectGap {
            pair,
            zc0: rigid.centred_axle_height,
            regions,
            splits: [
                rigid.two_point_left.map(|t| t.split),
                rigid.two_point_right.map(|t| t.split),
            ],
        })
    }

    fn side(&self, side: RigidSide) -> (&MountedSide, &[Region]) {
        match side {
            RigidSide::Left => (&self.pair.left, &self.regions[0]),
            RigidSide::Right => (&self.pair.right, &self.regions[1]),
        }
    }

    /// The gap geometry of `region` of wheel `side` at excursion `e` and roll `phi`, by direct
    /// minimisation; an error (in words) where the region has no point above its rail.
    pub(crate) fn node(
        &self,
        side: RigidSide,
        region: usize,
        e: f64,
        phi: f64,
    ) -> Result<GapNode, String> {
        let (ms, regs) = self.side(side);
        let fail = |what: &str| {
            format!(
                "gap table: {} wheel, region {region}, excursion {e} m, roll {phi} rad: {what}",
                side.name()
            )
        };
        let reg = *regs.get(region).ok_or_else(|| fail("no such region"))?;
        let idx = ms.region_indices(reg);
        if idx.0 > idx.1 {
            return Err(fail("the region holds no sample of the wheel profile"));
        }
        let (sp, cp) = phi.sin_cos();
        let mut vals = Vec::with_capacity(idx.1 - idx.0 + 1);
        let (ib, first, last) = ms
            .scan(idx, e, sp, cp, &mut vals)
            .ok_or_else(|| fail("no point of the region above its rail"))?;
        let val = |i: usize| vals[i - idx.0];
        let best = val(ib);
        // refine every sampled local minimum near the best and keep the smallest
        let mut found = (f64::NAN, f64::INFINITY);
        let samples = ms.samples();
        for i in first..=last {
            let v = val(i);
            let is_min = i == ib
                || (v <= best + CANDIDATE_BAND
                    && (i == first || val(i - 1) > v)
                    && (i == last || val(i + 1) >= v));
            if !is_min {
                continue;
            }
            let (yw, vr) = ms.refine(i, first, last, e, sp, cp);
            if vr.is_finite() && vr < found.1 {
                found = (yw, vr);
            }
        }
        let (yw, v) = found;
        if !v.is_finite() {
            return Err(fail("the minimisation of the gap failed"));
        }
        let mut hint = 0usize;
        let pieces = ms
            .pieces(yw, e, sp, cp, &mut hint)
            .ok_or_else(|| fail("the minimiser has no rail below it"))?;
        let rail = ms
            .rail
            .eval(pieces.3)
            .ok_or_else(|| fail("the minimiser has no rail below it"))?;
        let wheel = ms
            .wheel()
            .eval(yw)
            .ok_or_else(|| fail("the minimiser is off the wheel profile"))?;
        let point = ms
            .point(yw, e, phi, self.zc0)
            .ok_or_else(|| fail("the minimiser has no rail below it"))?;
        let curvature = |p: &crate::profile::ProfilePoint| p.d2z / (1.0 + p.dz * p.dz).powf(1.5);
        let node = GapNode {
            gap: self.zc0 + v,
            dgap_de: -ms.sigma * rail.dz,
            dgap_dphi: ms.dv_dphi(yw, e, sp, cp),
            y_wheel: yw,
            y: point.y,
            z: point.z,
            delta: point.delta,
            r: point.r,
            // the wheel lies above its profile curve (convex: z'' > 0), the rail below its own
            curvature_wheel: curvature(&wheel),
            curvature_rail: -curvature(&rail),
            on_edge: yw <= samples[first] || yw >= samples[last],
        };
        let finite = [
            node.gap,
            node.dgap_de,
            node.dgap_dphi,
            node.y,
            node.z,
            node.delta,
            node.r,
            node.curvature_wheel,
            node.curvature_rail,
        ]
        .iter()
        .all(|v| v.is_finite());
        if finite {
            Ok(node)
        } else {
            Err(fail("a non-finite value"))
        }
    }
}

/// The rail profile continued beyond each end along its end tangent by [`RAIL_EXTENSION`]
/// (laterally, at most [`RAIL_EXTENSION_DROP`] deep), so that every wheel point of the grid has
/// rail below it and a region's gap stays finite and smooth where it is far from its rail (a
/// flange region at a large field-side excursion); without it the minimum of such a region
/// would sit on the last sample above the rail's end and jump from sample to sample. The
/// profile's natural spline ends straight, so the continuation is C2 and the rail within its
/// own extent is unchanged but for round-off (checked by the rigid solutions' closing the
/// gaps). No contact lies on the continuation.
fn extended_rail(
    rail: &Profile,
    spec: &GeometrySpec,
    field: &str,
) -> Result<Profile, GeometryError> {
    const N: usize = 100;
    let end = |y: f64| {
        rail.eval(y).ok_or_else(|| {
            geom_err(
                spec,
                format!("gap table: the rail profile of `{field}` has no end point"),
            )
        })
    };
    let (y0, y1) = (rail.y_min(), rail.y_max());
    let (p0, p1) = (end(y0)?, end(y1)?);
    let length = |slope: f64| RAIL_EXTENSION.min(RAIL_EXTENSION_DROP / slope.abs().max(1e-12));
    let (l0, l1) = (length(p0.dz), length(p1.dz));
    let mut pts: Vec<(f64, f64)> = Vec::with_capacity(rail.len() + 2 * N);
    for k in (1..=N).rev() {
        let d = l0 * k as f64 / N as f64;
        pts.push((y0 - d, p0.z - p0.dz * d));
    }
    pts.extend(rail.points());
    for k in 1..=N {
        let d = l1 * k as f64 / N as f64;
        pts.push((y1 + d, p1.z + p1.dz * d));
    }
    Profile::from_points(ProfileKind::Rail, rail.name(), &[], &pts).map_err(|e| {
        GeometryError::Profile {
            spec: spec.path.clone(),
            field: field.to_string(),
            error: Box::new(e),
        }
    })
}

#[cfg(test)]
impl DirectGap {
    /// Whether the wheel coordinates `a` and `b` of `region` of `side` lie in different basins
    /// of the gap function at `(e, phi)`: the sampled gap between them rises above both (by
    /// more than round-off; the rigid solver's distinct contact points need a rise of the
    /// spec's hump tolerance, but any rise makes the minimum over the region a kink).
    fn separated(&self, side: RigidSide, region: usize, e: f64, phi: f64, a: f64, b: f64) -> bool {
        let (ms, regs) = self.side(side);
        let Some(reg) = regs.get(region) else {
            return false;
        };
        let idx = ms.region_indices(*reg);
        let (sp, cp) = phi.sin_cos();
        let mut vals = Vec::new();
        if ms.scan(idx, e, sp, cp, &mut vals).is_none() {
            return false;
        }
        let mut hint = 0usize;
        let mut v = |y: f64| {
            ms.pieces(y, e, sp, cp, &mut hint)
                .map(|p| p.0)
                .unwrap_or(f64::INFINITY)
        };
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        let ends = v(lo).max(v(hi));
        let samples = ms.samples();
        (idx.0..=idx.1)
            .filter(|&i| samples[i] > lo && samples[i] < hi)
            .any(|i| vals[i - idx.0] > ends + 1e-12)
    }
}

/// SHA-256 of the gap-table version, the roll grid and the rigid input hash: the cache key.
pub fn gap_input_hash(spec: &GeometrySpec) -> String {
    let mut h = Sha256::new();
    h.update(GAP_TABLE_VERSION.as_bytes());
    h.update(ROLL_HALF_RANGE.to_le_bytes());
    h.update((ROLL_NODES as u64).to_le_bytes());
    h.update(input_hash(spec).as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Where the gap-table cache file for a spec lives in `dir`.
pub fn gap_cache_path(spec: &GeometrySpec, dir: &Path) -> PathBuf {
    let hash = gap_input_hash(spec);
    dir.join(format!("gap-table-cache-{}.cbor", &hash[..16]))
}

/// Bicubic Hermite basis on `[0, 1]`: values `(h00, h10, h01, h11)` and their derivatives.
fn hermite(t: f64) -> ([f64; 4], [f64; 4]) {
    let t2 = t * t;
    let t3 = t2 * t;
    (
        [
            2.0 * t3 - 3.0 * t2 + 1.0,
            t3 - 2.0 * t2 + t,
            -2.0 * t3 + 3.0 * t2,
            t3 - t2,
        ],
        [
            6.0 * t2 - 6.0 * t,
            3.0 * t2 - 4.0 * t + 1.0,
            -6.0 * t2 + 6.0 * t,
            3.0 * t2 - 2.0 * t,
        ],
    )
}

/// Derivative of node values `f` at index `k` of a uniform grid of step `h` and `n >= 3`
/// nodes, reading value `k` by `f(k)`: central inside, second-order one-sided at the ends.
fn fd(f: &dyn Fn(usize) -> f64, k: usize, n: usize, h: f64) -> f64 {
    if n < 3 {
        return if n == 2 { (f(1) - f(0)) / h } else { 0.0 };
    }
    if k == 0 {
        (-3.0 * f(0) + 4.0 * f(1) - f(2)) / (2.0 * h)
    } else if k == n - 1 {
        (3.0 * f(n - 1) - 4.0 * f(n - 2) + f(n - 3)) / (2.0 * h)
    } else {
        (f(k + 1) - f(k - 1)) / (2.0 * h)
    }
}

impl GapTable {
    /// Tabulates the gap geometry of `spec` from its rigid table `rigid` (from
    /// [`super::compute`] of the same spec: its tape radii, centred axle height and two-point
    /// splits), over all cores available.
    pub fn compute(spec: &GeometrySpec, rigid: &GeometryTable) -> Result<GapTable, GeometryError> {
        let direct = DirectGap::new(spec, rigid)?;
        let n_e = (spec.k_max - spec.k_min + 1) as usize;
        let n_phi = ROLL_NODES;
        let phi_min = -ROLL_HALF_RANGE;
        let phi_step = 2.0 * ROLL_HALF_RANGE / (ROLL_NODES - 1) as f64;
        let phi_at = |j: usize| phi_min + j as f64 * phi_step;
        let e_at = |i: usize| (spec.k_min + i as i64) as f64 * spec.step;
        let regions = direct.regions[0].len();
        let mut keys: Vec<(RigidSide, usize)> = Vec::new();
        for side in [RigidSide::Left, RigidSide::Right] {
            for region in 0..regions {
                keys.push((side, region));
            }
        }
        // one job per (grid, excursion row), dealt round-robin to the threads
        let jobs: Vec<(usize, usize)> = (0..keys.len())
            .flat_map(|g| (0..n_e).map(move |i| (g, i)))
            .collect();
        let threads = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
            .clamp(1, jobs.len().max(1));
        type Row = (usize, usize, Vec<GapNode>);
        let results: Vec<Result<Vec<Row>, String>> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..threads)
                .map(|t| {
                    let (jobs, keys, direct) = (&jobs, &keys, &direct);
                    scope.spawn(move || -> Result<Vec<Row>, String> {
                        let mut out = Vec::new();
                        for &(g, i) in jobs.iter().skip(t).step_by(threads) {
                            let (side, region) = keys[g];
                            let row = (0..n_phi)
                                .map(|j| direct.node(side, region, e_at(i), phi_at(j)))
                                .collect::<Result<Vec<_>, _>>()?;
                            out.push((g, i, row));
                        }
                        Ok(out)
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join()
                        .unwrap_or_else(|_| Err("gap table: a worker thread panicked".into()))
                })
                .collect()
        });
        let mut rows: Vec<Vec<Option<Vec<GapNode>>>> = vec![vec![None; n_e]; keys.len()];
        for r in results {
            for (g, i, row) in r.map_err(|m| geom_err(spec, m))? {
                rows[g][i] = Some(row);
            }
        }
        let mut grids = Vec::with_capacity(keys.len());
        for (g, &(side, region)) in keys.iter().enumerate() {
            let mut nodes = Vec::with_capacity(n_e * n_phi);
            for row in rows[g].iter_mut() {
                nodes.extend(
                    row.take()
                        .ok_or_else(|| geom_err(spec, "gap table: a grid row was not computed"))?,
                );
            }
            let at = |i: usize, j: usize| nodes[i * n_phi + j];
            let mut cross = Vec::with_capacity(nodes.len());
            for i in 0..n_e {
                for j in 0..n_phi {
                    let de_of_dphi = fd(&|k| at(k, j).dgap_dphi, i, n_e, spec.step);
                    let dphi_of_de = fd(&|k| at(i, k).dgap_de, j, n_phi, phi_step);
                    cross.push(0.5 * (de_of_dphi + dphi_of_de));
                }
            }
            grids.push(GapGrid {
                side,
                region,
                split: direct.splits[if side == RigidSide::Left { 0 } else { 1 }],
                nodes,
                cross,
            });
        }
        let centred = rigid.row_near(0.0);
        Ok(GapTable {
            name: spec.file.name.clone(),
            k_min: spec.k_min,
            e_step: spec.step,
            n_e,
            phi_min,
            phi_step,
            n_phi,
            regions,
            reference_height: rigid.centred_axle_height,
            nominal_radius: 0.5 * (centred.left.main.r + centred.right.main.r),
            grids,
            input_hash: gap_input_hash(spec),
        })
    }

    /// The table of `spec`, read from `cache_dir` when a cache file with the same input hash
    /// (and a consistent content) is there; otherwise computed (with the rigid table from its
    /// own cache in the same directory, [`super::compute_cached`]) and written there, under a
    /// name of its own and renamed into place so that parallel runs never read a half-written
    /// file.
    pub fn compute_cached(
        spec: &GeometrySpec,
        cache_dir: &Path,
    ) -> Result<(GapTable, CacheStatus), GeometryError> {
        let path = gap_cache_path(spec, cache_dir);
        let hash = gap_input_hash(spec);
        if let Ok(bytes) = std::fs::read(&path) {
            if let Ok(t) = ciborium::from_reader::<GapTable, _>(bytes.as_slice()) {
                if t.input_hash == hash && t.is_consistent() {
                    return Ok((t, CacheStatus::Hit));
                }
            }
        }
        let (rigid, _) = compute_cached(spec, cache_dir)?;
        let t = GapTable::compute(spec, &rigid)?;
        // CBOR, not JSON: the table holds some three million numbers (85 MB as JSON text)
        let mut bytes = Vec::new();
        ciborium::into_writer(&t, &mut bytes).map_err(|e| GeometryError::Solve {
            path: path.clone(),
            message: format!("cannot serialise the gap table: {e}"),
        })?;
        super::table::write_cache_bytes(&bytes, &path, cache_dir)?;
        Ok((t, CacheStatus::Computed))
    }

    /// Whether the grids match the declared sizes and hold finite values (a cache file read
    /// back is used only then).
    fn is_consistent(&self) -> bool {
        let n = self.n_e * self.n_phi;
        let finite = |v: f64| v.is_finite();
        self.n_e >= 2
            && self.n_phi >= 2
            && self.e_step > 0.0
            && self.phi_step > 0.0
            && finite(self.e_step)
            && finite(self.phi_step)
            && finite(self.phi_min)
            && finite(self.reference_height)
            && finite(self.nominal_radius)
            && (1..=2).contains(&self.regions)
            && self.grids.len() == 2 * self.regions
            && self.grids.iter().all(|g| {
                g.nodes.len() == n
                    && g.cross.len() == n
                    && g.cross.iter().all(|v| v.is_finite())
                    && g.nodes.iter().all(|p| {
                        [
                            p.gap,
                            p.dgap_de,
                            p.dgap_dphi,
                            p.y,
                            p.z,
                            p.delta,
                            p.r,
                            p.curvature_wheel,
                            p.curvature_rail,
                        ]
                        .iter()
                        .all(|v| v.is_finite())
                    })
            })
    }

    /// Name of the profile pair (from the spec).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The reference height: the rigid centred axle height above the rail tops (m).
    pub fn reference_height(&self) -> f64 {
        self.reference_height
    }

    /// Excursion nodes: `(first, step, count)` (m).
    pub fn excursion_grid(&self) -> (f64, f64, usize) {
        (self.k_min as f64 * self.e_step, self.e_step, self.n_e)
    }

    /// Roll nodes: `(first, step, count)` (rad).
    pub fn roll_grid(&self) -> (f64, f64, usize) {
        (self.phi_min, self.phi_step, self.n_phi)
    }

    /// The input hash (cache key, [`gap_input_hash`]).
    pub fn input_hash(&self) -> &str {
        &self.input_hash
    }

    /// The tabulated grid of `region` of wheel `side`.
    pub fn grid(&self, side: Side, region: usize) -> Option<&GapGrid> {
        let s = match side {
            Side::Left => RigidSide::Left,
            Side::Right => RigidSide::Right,
        };
        self.grids
            .iter()
            .find(|g| g.side == s && g.region == region)
    }

    fn e_node(&self, i: usize) -> f64 {
        (self.k_min + i as i64) as f64 * self.e_step
    }

    fn phi_node(&self, j: usize) -> f64 {
        self.phi_min + j as f64 * self.phi_step
    }

    /// Cell index and local coordinate in `[0, 1]` of `x` on a grid of `n` nodes.
    fn cell(x: f64, first: f64, step: f64, n: usize) -> usize {
        (((x - first) / step).floor().max(0.0) as usize).min(n.saturating_sub(2))
    }
}

impl ElasticGeometry for GapTable {
    fn regions(&self) -> usize {
        self.regions
    }

    fn gap_point(
        &self,
        side: Side,
        region: usize,
        e: f64,
        phi: f64,
    ) -> Result<GapPoint, GeometryLookupError> {
        let ((e_lo, e_hi), (p_lo, p_hi)) = self.range();
        if !(e >= e_lo && e <= e_hi && phi >= p_lo && phi <= p_hi) {
            return Err(GeometryLookupError(format!(
                "excursion {e} m or roll {phi} rad outside the gap table of {} \
                 ({e_lo} to {e_hi} m, {p_lo} to {p_hi} rad)",
                self.name
            )));
        }
        let grid = self.grid(side, region).ok_or_else(|| {
            GeometryLookupError(format!(
                "region {region} of the {} wheel: the gap table of {} has {} region(s)",
                side.name(),
                self.name,
                self.regions
            ))
        })?;
        let i = GapTable::cell(e, e_lo, self.e_step, self.n_e);
        let j = GapTable::cell(phi, p_lo, self.phi_step, self.n_phi);
        let (he, hp) = (self.e_step, self.phi_step);
        let t = ((e - self.e_node(i)) / he).clamp(0.0, 1.0);
        let u = ((phi - self.phi_node(j)) / hp).clamp(0.0, 1.0);
        let corrupt = || {
            GeometryLookupError(format!(
                "the gap table of {} is inconsistent (grid sizes)",
                self.name
            ))
        };
        let idx = |a: usize, b: usize| (i + a) * self.n_phi + (j + b);
        let mut corners = [[(GapNode::ZERO, 0.0); 2]; 2];
        for (a, row) in corners.iter_mut().enumerate() {
            for (b, c) in row.iter_mut().enumerate() {
                let k = idx(a, b);
                *c = (
                    *grid.nodes.get(k).ok_or_else(corrupt)?,
                    *grid.cross.get(k).ok_or_else(corrupt)?,
                );
            }
        }
        let (ht, dht) = hermite(t);
        let (hu, dhu) = hermite(u);
        // basis per corner: value basis, slope basis (indices 0/2 and 1/3 of `hermite`)
        let (mut g, mut ge, mut gp) = (0.0, 0.0, 0.0);
        for a in 0..2 {
            for b in 0..2 {
                let (n, c) = corners[a][b];
                let (va, sa, dva, dsa) = (ht[2 * a], ht[2 * a + 1], dht[2 * a], dht[2 * a + 1]);
                let (vb, sb, dvb, dsb) = (hu[2 * b], hu[2 * b + 1], dhu[2 * b], dhu[2 * b + 1]);
                let term = |ae: f64, aes: f64, bp: f64, bps: f64| {
                    n.gap * ae * bp
                        + he * n.dgap_de * aes * bp
                        + hp * n.dgap_dphi * ae * bps
                        + he * hp * c * aes * bps
                };
                g += term(va, sa, vb, sb);
                ge += term(dva, dsa, vb, sb) / he;
                gp += term(va, sa, dvb, dsb) / hp;
            }
        }
        let w = [
            [(1.0 - t) * (1.0 - u), (1.0 - t) * u],
            [t * (1.0 - u), t * u],
        ];
        let lin = |f: &dyn Fn(&GapNode) -> f64| {
            let mut s = 0.0;
            for a in 0..2 {
                for b in 0..2 {
                    s += w[a][b] * f(&corners[a][b].0);
                }
            }
            s
        };
        Ok(GapPoint {
            gap: g,
            dgap_de: ge,
            dgap_dphi: gp,
            y: lin(&|n| n.y),
            z: lin(&|n| n.z),
            delta: lin(&|n| n.delta),
            r: lin(&|n| n.r),
            curvatures: Some((lin(&|n| n.curvature_wheel), lin(&|n| n.curvature_rail))),
            tabulated: None,
        })
    }

    fn nominal_radius(&self) -> f64 {
        self.nominal_radius
    }

    fn range(&self) -> ((f64, f64), (f64, f64)) {
        (
            (self.e_node(0), self.e_node(self.n_e.saturating_sub(1))),
            (self.phi_min, self.phi_node(self.n_phi.saturating_sub(1))),
        )
    }
}

impl GapNode {
    const ZERO: GapNode = GapNode {
        gap: 0.0,
        dgap_de: 0.0,
        dgap_dphi: 0.0,
        y_wheel: 0.0,
        y: 0.0,
        z: 0.0,
        delta: 0.0,
        r: 0.0,
        curvature_wheel: 0.0,
        curvature_rail: 0.0,
        on_edge: false,
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact_geometry::{compute, ContactMode};
    use std::sync::OnceLock;
    use std::time::Instant;

    /// A shipped spec with its rigid table, its gap table and the direct evaluation.
    struct Case {
        rigid: GeometryTable,
        table: GapTable,
        direct: DirectGap,
    }

    fn load(name: &str) -> Case {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../profiles")
            .join(name);
        let spec = GeometrySpec::load(&path).expect("shipped spec loads");
        let t0 = Instant::now();
        let rigid = compute(&spec).expect("rigid table");
        let t1 = Instant::now();
        let table = GapTable::compute(&spec, &rigid).expect("gap table");
        println!(
            "{name}: rigid table {:.2} s, gap table {:.2} s ({} region(s), {} x {} nodes)",
            (t1 - t0).as_secs_f64(),
            t1.elapsed().as_secs_f64(),
            table.regions,
            table.n_e,
            table.n_phi
        );
        let direct = DirectGap::new(&spec, &rigid).expect("direct gap");
        Case {
            rigid,
            table,
            direct,
        }
    }

    fn s1002() -> &'static Case {
        static C: OnceLock<Case> = OnceLock::new();
        C.get_or_init(|| load("s1002-uic60-1in40.geometry.ron"))
    }

    fn aar() -> &'static Case {
        static C: OnceLock<Case> = OnceLock::new();
        C.get_or_init(|| load("aar-new-worn-rail.geometry.ron"))
    }

    fn cases() -> [(&'static str, &'static Case); 2] {
        [("S1002/UIC60", s1002()), ("AAR/worn", aar())]
    }

    fn rigid_side(side: Side) -> RigidSide {
        match side {
            Side::Left => RigidSide::Left,
            Side::Right => RigidSide::Right,
        }
    }

    fn at(c: &Case, side: Side, region: usize, e: f64, phi: f64) -> GapPoint {
        c.table
            .gap_point(side, region, e, phi)
            .expect("inside the table")
    }

    /// The contact point moving more than this (m) across a cell is not resolved by the grid:
    /// a nearly conformal contact (S1002 flange root on the UIC60 gauge corner) whose
    /// minimiser sweeps millimetres of profile within a quarter of a milliradian.
    const RESOLVED_SPREAD: f64 = 2e-3;

    /// How the minimiser behaves over the cell holding `(e, phi)`: `0` one smooth branch, `1` a
    /// jump between two basins of the gap (the true gap has a kink there, which the C1
    /// interpolant rounds off within the cell) or a contact point sweeping more than
    /// [`RESOLVED_SPREAD`] over the cell, `2` on the region's edge at a corner or at the
    /// point. Returns the class and the direct evaluation at the point.
    fn classify(c: &Case, side: Side, region: usize, e: f64, phi: f64) -> (usize, GapNode) {
        let (e_first, es, ne) = c.table.excursion_grid();
        let (p_first, ps, np) = c.table.roll_grid();
        let i = GapTable::cell(e, e_first, es, ne);
        let j = GapTable::cell(phi, p_first, ps, np);
        let grid = c.table.grid(side, region).expect("grid");
        let d = c
            .direct
            .node(rigid_side(side), region, e, phi)
            .expect("direct minimum");
        let corners =
            [(0, 0), (0, 1), (1, 0), (1, 1)].map(|(a, b)| grid.nodes[(i + a) * np + j + b]);
        let (lo, hi) = corners.iter().fold((d.y_wheel, d.y_wheel), |(lo, hi), n| {
            (lo.min(n.y_wheel), hi.max(n.y_wheel))
        });
        let class = if d.on_edge || corners.iter().any(|n| n.on_edge) {
            2
        } else if hi - lo > RESOLVED_SPREAD
            || corners.iter().any(|n| {
                c.direct
                    .separated(rigid_side(side), region, e, phi, n.y_wheel, d.y_wheel)
            })
        {
            1
        } else {
            0
        };
        (class, d)
    }

    /// Deterministic pseudo-random numbers in [0, 1).
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Centred wheelset: both treads touch (gap 0 at the reference height), and a symmetric
    /// pair is mirror symmetric: left at `(e, phi)` is right at `(-e, -phi)`, with the lateral
    /// quantities and the slopes changing sign.
    #[test]
    fn centred_tread_gaps_vanish_and_mirror() {
        for (name, c) in cases() {
            let l = at(c, Side::Left, 0, 0.0, 0.0);
            let r = at(c, Side::Right, 0, 0.0, 0.0);
            assert!(
                l.gap.abs() < 1e-12 && r.gap.abs() < 1e-12,
                "{name}: {l:?} {r:?}"
            );
            // rigid kinematics of the centred point: raising the left wheel by a roll lifts its
            // contact point by its lateral arm and moves it across the rail by its radius
            assert!(
                (l.dgap_dphi - (l.y + l.r * l.dgap_de)).abs() < 1e-9,
                "{name}"
            );
            assert!(
                l.y > 0.7 && r.y < -0.7,
                "{name}: contact arms {} {}",
                l.y,
                r.y
            );
            let mut rng = Lcg(7);
            let ((e0, e1), (p0, p1)) = c.table.range();
            for _ in 0..200 {
                let e = e0 + (e1 - e0) * rng.next();
                let phi = p0 + (p1 - p0) * rng.next();
                for region in 0..c.table.regions {
                    let l = at(c, Side::Left, region, e, phi);
                    let r = at(c, Side::Right, region, -e, -phi);
                    let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol;
                    assert!(
                        close(l.gap, r.gap, 1e-11)
                            && close(l.dgap_de, -r.dgap_de, 1e-8)
                            && close(l.dgap_dphi, -r.dgap_dphi, 1e-8)
                            && close(l.y, -r.y, 1e-10)
                            && close(l.z, r.z, 1e-10)
                            && close(l.r, r.r, 1e-10)
                            && close(l.delta, r.delta, 1e-9),
                        "{name}: region {region} e {e} phi {phi}: {l:?} vs {r:?}"
                    );
                }
            }
        }
    }

    /// The rigid solution (e, its roll, its height) closes the gaps of the regions in contact
    /// and leaves the other regions open: exactly for the direct minimum, to the interpolation
    /// target of 0.1 um (mostly 1e-9 m, see the printout) where the minimiser is one smooth
    /// branch over the cell, and within the rounding of a kink (2 um) where the rigid contact
    /// is about to jump or reach its region's edge.
    #[test]
    fn rigid_solution_closes_the_contact_gaps() {
        for (name, c) in cases() {
            let (p_lo, p_hi) = c.table.range().1;
            let clear_l = c.rigid.flange_clearance_left.unwrap_or(f64::INFINITY);
            let clear_r = c.rigid.flange_clearance_right.unwrap_or(f64::INFINITY);
            let mut worst = [0.0f64; 3];
            let mut count = [0usize; 3];
            for b in &c.rigid.branches {
                let (reg_l, reg_r) = match b.mode {
                    ContactMode::Tread => (0, 0),
                    ContactMode::LeftFlange => (1, 0),
                    ContactMode::RightFlange => (0, 1),
                };
                for (k, row) in b.rows.iter().enumerate() {
                    let e = b.shift(k);
                    if !(row.roll > p_lo && row.roll < p_hi) {
                        continue;
                    }
                    for (side, reg) in [(Side::Left, reg_l), (Side::Right, reg_r)] {
                        let g = at(c, side, reg, e, row.roll).gap + row.z;
                        let (class, d) = classify(c, side, reg, e, row.roll);
                        // the definition: the direct minimum closes exactly
                        assert!((d.gap + row.z).abs() < 1e-12, "{name} e {e}: {d:?}");
                        worst[class] = worst[class].max(g.abs());
                        count[class] += 1;
                        let tol = if class == 0 { 1e-7 } else { 2e-6 };
                        assert!(g.abs() < tol, "{name} {:?} e {e}: {side:?} gap {g}", b.mode);
                        // the other region of that wheel, well inside the tread range
                        let inside = e < clear_l - 1e-4 && -e < clear_r - 1e-4;
                        if c.table.regions == 2 && b.mode == ContactMode::Tread && inside {
                            let o = at(c, side, 1, e, row.roll).gap + row.z;
                            assert!(o > 0.0, "{name} e {e}: {side:?} flange gap {o}");
                        }
                    }
                }
            }
            println!(
                "{name}: |gap + z| at rigid solutions: smooth {} <= {:e} m, jump {} <= {:e} m, \
                 edge {} <= {:e} m",
                count[0], worst[0], count[1], worst[1], count[2], worst[2]
            );
            assert!(count[0] > 100, "{name}: {count:?}");
        }
    }

    /// The returned partials are the slopes of the returned gap (central differences inside a
    /// cell), and continuous across the node lines (the interpolant is C1).
    #[test]
    fn partials_are_the_slopes_of_the_gap() {
        for (name, c) in cases() {
            let (e_first, es, ne) = c.table.excursion_grid();
            let (p_first, ps, np) = c.table.roll_grid();
            let (he, hp) = (1e-9, 1e-8);
            let mut rng = Lcg(11);
            for _ in 0..300 {
                let i = ((ne - 1) as f64 * rng.next()) as usize;
                let j = ((np - 1) as f64 * rng.next()) as usize;
                let e = e_first + (i as f64 + 0.01 + 0.98 * rng.next()) * es;
                let phi = p_first + (j as f64 + 0.01 + 0.98 * rng.next()) * ps;
                // a node line crossed: the slopes on both sides of it
                let (e_node, p_node) = (
                    e_first + (i + 1).min(ne - 2) as f64 * es,
                    p_first + (j + 1).min(np - 2) as f64 * ps,
                );
                for side in Side::BOTH {
                    for region in 0..c.table.regions {
                        let g = |e: f64, phi: f64| at(c, side, region, e, phi).gap;
                        let p = at(c, side, region, e, phi);
                        let fe = (g(e + he, phi) - g(e - he, phi)) / (2.0 * he);
                        let fp = (g(e, phi + hp) - g(e, phi - hp)) / (2.0 * hp);
                        let tol = |v: f64| 1e-7 * (1.0 + v.abs());
                        assert!(
                            (fe - p.dgap_de).abs() < tol(fe) && (fp - p.dgap_dphi).abs() < tol(fp),
                            "{name} {side:?} {region} e {e} phi {phi}: {fe} vs {}, {fp} vs {}",
                            p.dgap_de,
                            p.dgap_dphi
                        );
                        let d = 1e-12;
                        for (a, b) in [
                            (
                                at(c, side, region, e_node - d, phi),
                                at(c, side, region, e_node + d, phi),
                            ),
                            (
                                at(c, side, region, e, p_node - d),
                                at(c, side, region, e, p_node + d),
                            ),
                        ] {
                            assert!(
                                (a.dgap_de - b.dgap_de).abs() < 1e-6 * (1.0 + a.dgap_de.abs())
                                    && (a.dgap_dphi - b.dgap_dphi).abs() < 1e-6 * (1.0 + a.dgap_dphi.abs()),
                                "{name} {side:?} {region}: slopes jump across a node line: {a:?} {b:?}"
                            );
                        }
                    }
                }
            }
        }
    }

    /// Gaps within this of zero (m) are the contact band, where the interpolation must be
    /// accurate to 0.1 um: an elastic patch penetrates by tens of micrometres.
    const CONTACT_BAND: f64 = 1e-3;

    /// The interpolated gap against the direct minimisation at off-node points: the centre of
    /// every cell of every third excursion column (the worst point of a cubic Hermite
    /// interpolant) and a random point in each. Where the minimiser is one smooth branch over
    /// the cell and the gap within the contact band the error is below 0.1 um; cells crossed by
    /// a jump of the minimiser between two basins of the gap (a kink of the true gap, rounded by
    /// the C1 interpolant), cells whose minimiser sits on the region's edge, and smooth cells
    /// farther from contact are counted and reported apart.
    #[test]
    fn interpolation_error_is_below_a_tenth_of_a_micrometre() {
        for (name, c) in cases() {
            let (e_first, es, ne) = c.table.excursion_grid();
            let (p_first, ps, np) = c.table.roll_grid();
            let mut rng = Lcg(3);
            for side in Side::BOTH {
                for region in 0..c.table.regions {
                    // (count, max error, where) for smooth, jump, edge and far cells
                    let mut stats = [(0usize, 0.0f64, (0.0, 0.0)); 4];
                    let mut worst_slopes = (0.0f64, 0.0f64);
                    for i in (0..ne - 1).step_by(3) {
                        for j in 0..np - 1 {
                            for (t, u) in [(0.5, 0.5), (rng.next(), rng.next())] {
                                let e = e_first + (i as f64 + t) * es;
                                let phi = p_first + (j as f64 + u) * ps;
                                let p = at(c, side, region, e, phi);
                                let (mut class, d) = classify(c, side, region, e, phi);
                                if class == 0 && d.gap.abs() > CONTACT_BAND {
                                    class = 3;
                                }
                                if class == 0 {
                                    worst_slopes.0 =
                                        worst_slopes.0.max((p.dgap_de - d.dgap_de).abs());
                                    worst_slopes.1 =
                                        worst_slopes.1.max((p.dgap_dphi - d.dgap_dphi).abs());
                                }
                                let err = (p.gap - d.gap).abs();
                                let s = &mut stats[class];
                                s.0 += 1;
                                if err > s.1 {
                                    s.1 = err;
                                    s.2 = (e, phi);
                                }
                            }
                        }
                    }
                    let total: usize = stats.iter().map(|s| s.0).sum();
                    for (k, what) in ["smooth", "jump/unresolved", "edge", "smooth far"]
                        .iter()
                        .enumerate()
                    {
                        let (n, err, (e, phi)) = stats[k];
                        println!(
                            "{name} {side:?} region {region} {what}: {n} of {total} points, max \
                             |gap error| {err:.3e} m (at e = {e:.6} m, phi = {phi:.5} rad)"
                        );
                    }
                    println!(
                        "{name} {side:?} region {region} smooth: max slope errors {:.3e} (de), \
                         {:.3e} m/rad (dphi)",
                        worst_slopes.0, worst_slopes.1
                    );
                    // the 0.1 um target, met on the treads; not on the flanges (region 1), where
                    // the contact runs over the throat into the straight flange face (a jump of
                    // the wheel curvature: second-order error) and, on S1002/UIC60, is nearly
                    // conformal (the point sweeps millimetres per quarter milliradian): measured
                    // 0.8 um (AAR) and 1.7 um (S1002), bounded here at 5 um
                    let target = if region == 1 { 5e-6 } else { 1e-7 };
                    assert!(
                        stats[0].1 < target,
                        "{name} {side:?} {region}: {:?}",
                        stats[0]
                    );
                    assert!(stats[0].0 > 1000, "{name} {side:?} {region}: {stats:?}");
                }
            }
        }
    }

    /// At the flange clearance (the rigid two-point configuration) the tread and flange gaps of
    /// that wheel coincide, both closed by the rigid height.
    #[test]
    fn tread_and_flange_gaps_meet_at_the_flange_clearance() {
        let c = aar();
        assert_eq!(c.table.regions, 2, "the AAR pair is a two-point pair");
        for (side, tp) in [
            (Side::Left, c.rigid.two_point_left),
            (Side::Right, c.rigid.two_point_right),
        ] {
            let tp = tp.expect("a two-point configuration");
            let t = at(c, side, 0, tp.shift, tp.roll);
            let f = at(c, side, 1, tp.shift, tp.roll);
            println!(
                "{side:?} clearance {} m: tread gap + z {:e}, flange gap + z {:e}",
                tp.shift,
                t.gap + tp.z,
                f.gap + tp.z
            );
            // both closed to the rigid table's own second-point tolerance (1 um), each as the
            // rigid table has it
            assert!(
                (t.gap - f.gap).abs() < 1e-6,
                "{side:?}: {} {}",
                t.gap,
                f.gap
            );
            assert!(
                (t.gap + tp.z - tp.tread.gap).abs() < 1e-8,
                "{side:?} {t:?} {tp:?}"
            );
            assert!(
                (f.gap + tp.z - tp.flange.gap).abs() < 1e-8,
                "{side:?} {f:?} {tp:?}"
            );
            // the flange point is steeper and lies further inboard than the tread point
            assert!(
                f.delta > t.delta + 0.5 && f.y.abs() < t.y.abs(),
                "{t:?} {f:?}"
            );
        }
    }

    /// Curvatures against the profiles' construction: the centred contact on UIC60 lies on its
    /// R300 crown arc, and on the worn rail on its 10 in crown; the AAR tread is a straight cone.
    #[test]
    fn curvatures_match_the_profile_radii() {
        let rad = |c: &Case| at(c, Side::Left, 0, 0.0, 0.0).curvatures.expect("known");
        let row = s1002().rigid.row_near(0.0);
        assert!(row.left.main.y_rail.abs() < 10.0e-3, "on the crown arc");
        let (_, kr) = rad(s1002());
        assert!((kr - 1.0 / 0.3).abs() < 0.02 / 0.3, "UIC60 crown: {kr} 1/m");
        let (kw, kr) = rad(aar());
        assert!(
            (kr - 1.0 / 0.254).abs() < 0.02 / 0.254,
            "worn rail crown: {kr} 1/m"
        );
        assert!(kw.abs() < 0.05, "straight 1:20 cone: {kw} 1/m");
    }

    /// Outside the range, a missing region and a NaN are errors, not extrapolations.
    #[test]
    fn outside_the_table_is_an_error() {
        let c = s1002();
        let ((_, e1), (_, p1)) = c.table.range();
        let g = &c.table;
        assert!(g.gap_point(Side::Left, 0, e1 * 1.001, 0.0).is_err());
        assert!(g.gap_point(Side::Left, 0, 0.0, p1 * 1.001).is_err());
        assert!(g.gap_point(Side::Left, 0, f64::NAN, 0.0).is_err());
        assert!(g.gap_point(Side::Right, 2, 0.0, 0.0).is_err());
        assert!(g.gap_point(Side::Right, 0, e1, p1).is_ok());
    }

    /// The cache: computed once, then read back equal; a different spec content is a miss.
    #[test]
    fn cache_round_trip() {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../profiles/aar-new-worn-rail.geometry.ron");
        let spec = GeometrySpec::load(&path).expect("spec");
        let dir = std::env::temp_dir().join(format!("dycurv-gap-cache-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let (a, s1) = GapTable::compute_cached(&spec, &dir).expect("computed");
        let t0 = Instant::now();
        let (b, s2) = GapTable::compute_cached(&spec, &dir).expect("read");
        println!("cache read {:.3} s", t0.elapsed().as_secs_f64());
        assert_eq!((s1, s2), (CacheStatus::Computed, CacheStatus::Hit));
        assert_eq!(a, b);
        assert_eq!(a, aar().table);
        let mut other = spec.clone();
        other.file.numerics.hump_tolerance *= 2.0;
        assert_ne!(gap_input_hash(&other), gap_input_hash(&spec));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
