//! A wheelset geometry prepared from a geometry spec (profiles and mounting): the rigid
//! contact tables, and on first request the gap table an elastic contact needs
//! ([`crate::contact_geometry::GapTable`], computed once and cached beside the spec), so that
//! a vehicle only pays for the gap table when one of its wheelsets is elastic.

use super::geometry::ElasticGeometry;
use crate::contact_geometry::{ContactTables, GapTable, GeometrySpec};
use crate::wheel_rail_contact::{GeometryLookupError, PointGeometry, Side, WheelsetGeometry};
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

/// The rigid tables of a spec, with its gap table computed on demand.
pub struct SpecGeometry {
    tables: ContactTables,
    spec: GeometrySpec,
    cache_dir: PathBuf,
    gap: OnceLock<Result<Arc<GapTable>, String>>,
}

impl SpecGeometry {
    /// The rigid `tables` computed from `spec`, whose caches live in `cache_dir`.
    pub fn new(tables: ContactTables, spec: GeometrySpec, cache_dir: PathBuf) -> Self {
        SpecGeometry {
            tables,
            spec,
            cache_dir,
            gap: OnceLock::new(),
        }
    }
}

impl WheelsetGeometry for SpecGeometry {
    #[inline]
    fn tread(&self, side: Side, e: f64) -> Result<PointGeometry, GeometryLookupError> {
        self.tables.tread(side, e)
    }
    #[inline]
    fn flange(&self, side: Side, e: f64) -> Option<Result<PointGeometry, GeometryLookupError>> {
        self.tables.flange(side, e)
    }
    fn flange_clearance(&self, side: Side) -> Option<f64> {
        WheelsetGeometry::flange_clearance(&self.tables, side)
    }
    #[inline]
    fn roll(&self, flange_only: Option<Side>, e: f64) -> Result<(f64, f64), GeometryLookupError> {
        WheelsetGeometry::roll(&self.tables, flange_only, e)
    }
    #[inline]
    fn height(&self, flange_only: Option<Side>, e: f64) -> Result<(f64, f64), GeometryLookupError> {
        WheelsetGeometry::height(&self.tables, flange_only, e)
    }
    #[inline]
    fn roll_height(
        &self,
        flange_only: Option<Side>,
        e: f64,
    ) -> Result<((f64, f64), (f64, f64)), GeometryLookupError> {
        self.tables.roll_height(flange_only, e)
    }
    fn nominal_radius(&self) -> Result<f64, GeometryLookupError> {
        self.tables.nominal_radius()
    }
    /// The spec's gap table (computed on the first call, from the disk cache if it is there).
    fn elastic(&self) -> Result<Arc<dyn ElasticGeometry>, String> {
        let g = self.gap.get_or_init(|| {
            GapTable::compute_cached(&self.spec, &self.cache_dir)
                .map(|(t, _)| Arc::new(t))
                .map_err(|e| e.to_string())
        });
        match g {
            Ok(t) => Ok(t.clone() as Arc<dyn ElasticGeometry>),
            Err(e) => Err(e.clone()),
        }
    }
}
