//! The knobs of the records method (DESIGN §7, "Knobs"): what a fragment keeps, how records
//! resolve, how many fragments a record keeps exactly, and how fine its sub-sample masks are.

use std::fmt;

use crate::coverage::mask::MAX_BITS;
use crate::coverage::{CoverageMode, CoverageModeError, MaskCoverage};
use crate::filter::Filter;
use crate::geometry::tagging::TagOptions;

use super::geometry;

/// Which depth a fragment keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DepthMode {
    /// Depth at the pixel centre only: visibility by mask order.
    Center,
    /// The depth plane: visibility per sub-sample where depths interleave (interpenetration).
    Plane,
}

impl fmt::Display for DepthMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            DepthMode::Center => "center",
            DepthMode::Plane => "plane",
        })
    }
}

impl std::str::FromStr for DepthMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "center" | "centre" => Ok(DepthMode::Center),
            "plane" => Ok(DepthMode::Plane),
            _ => Err(format!(
                "unknown depth mode `{s}` (expected center or plane)"
            )),
        }
    }
}

/// How a record's visibility is resolved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResolveMode {
    /// Sub-sample masks: exact `F` where unoccluded, mask fractions where fragments overlap
    /// ([`super::resolve`]).
    Masks,
    /// Geometric fragments: visible regions by clipping, integrated exactly ([`geometry`]);
    /// the mask resolve past the piece budget.
    Geometry,
}

impl fmt::Display for ResolveMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ResolveMode::Masks => "masks",
            ResolveMode::Geometry => "geometry",
        })
    }
}

impl std::str::FromStr for ResolveMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "masks" | "mask" => Ok(ResolveMode::Masks),
            "geometry" => Ok(ResolveMode::Geometry),
            _ => Err(format!(
                "unknown resolve mode `{s}` (expected masks or geometry)"
            )),
        }
    }
}

/// Knobs of the records method (the memory/accuracy trade-off), with accuracy-first defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordsOptions {
    /// Fragments kept exactly per record; the rest fold into the tail. Default 8; at least 1
    /// (any larger value is accepted: a record never holds more slots than it has fragments).
    pub k: usize,
    /// Sub-sample mask bits per fragment (1..=4096). Default 256. The tail's per-sample
    /// visibility uses `min(mask_bits, 256)` of them ([`super::tail`]).
    pub mask_bits: u32,
    /// Depth kept per fragment. Default [`DepthMode::Plane`].
    pub depth: DepthMode,
    /// Evaluator of `F`. Default [`CoverageMode::Exact`].
    pub coverage: CoverageMode,
    /// Tag edges and keep records only at tagged pixels; `false` keeps records everywhere.
    /// Default true.
    pub tagging: bool,
    /// Small/thin polygon thresholds and interpenetration tagging.
    pub tags: TagOptions,
    /// Settle records whose one visible surface covers the whole footprint and is the
    /// z-buffer's sample there: they keep the z-buffer's colour, which is what their resolve
    /// gives, and store nothing. Default true; `false` resolves every record (the plain
    /// twin, equal bit for bit, `tests/records.rs`).
    pub settle: bool,
    /// How records are resolved. Default [`ResolveMode::Geometry`]: exact against the
    /// reference (1e-8) where the masks are off by 1e-4–2e-3.
    pub resolve: ResolveMode,
    /// Pieces the geometric resolve may make per record before it falls back to masks.
    /// Default [`geometry::DEFAULT_PIECE_BUDGET`].
    pub budget: u32,
}

/// Options the records method cannot run with.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RecordsOptionsError {
    #[error("records: k must be at least 1")]
    ZeroK,
    #[error("records: mask needs 1..={MAX_BITS} bits, got {0}")]
    MaskBits(u32),
    #[error("records: {0}")]
    Coverage(#[from] CoverageModeError),
}

impl RecordsOptions {
    /// The documented defaults.
    pub const DEFAULT: RecordsOptions = RecordsOptions {
        k: 8,
        mask_bits: 256,
        depth: DepthMode::Plane,
        coverage: CoverageMode::Exact,
        tagging: true,
        tags: TagOptions::DEFAULT,
        settle: true,
        resolve: ResolveMode::Geometry,
        budget: geometry::DEFAULT_PIECE_BUDGET,
    };

    /// Checks every knob's range.
    pub fn validate(&self) -> Result<(), RecordsOptionsError> {
        if self.k == 0 {
            return Err(RecordsOptionsError::ZeroK);
        }
        if !(1..=MAX_BITS).contains(&self.mask_bits) {
            return Err(RecordsOptionsError::MaskBits(self.mask_bits));
        }
        self.coverage.validate()?;
        Ok(())
    }

    /// The options a render runs with: these when they are valid, else each bad knob at its
    /// nearest valid value (k 0 → 1, mask bits clamped to 1..=4096, a bad coverage mode →
    /// exact), with the reason, so that no option value makes a render panic. (Front ends
    /// refuse bad options up front with [`Self::validate`].)
    pub(super) fn runnable(&self) -> (RecordsOptions, Option<RecordsOptionsError>) {
        let problem = self.validate().err();
        let mut o = *self;
        o.k = o.k.max(1);
        o.mask_bits = o.mask_bits.clamp(1, MAX_BITS);
        if o.coverage.validate().is_err() {
            o.coverage = CoverageMode::Exact;
        }
        (o, problem)
    }

    /// The evaluators of `F` and of the sub-sample masks for `filter` (options already
    /// [`runnable`](Self::runnable)), and the tail's sample set.
    pub(super) fn evaluators(
        &self,
        filter: Filter,
    ) -> Result<(crate::coverage::Coverage, MaskCoverage, MaskCoverage), CoverageModeError> {
        Ok((
            crate::coverage::Coverage::new(filter, self.coverage)?,
            MaskCoverage::new(filter, self.mask_bits)?,
            MaskCoverage::new(filter, super::tail::tail_bits(self.mask_bits))?,
        ))
    }
}

impl Default for RecordsOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}
