//! The resolve (DESIGN §7, "Resolve"): one record's fragments, front to back, to a colour.
//!
//! Fragments of one surface whose masks do not meet are adjacent pieces of that surface (the
//! polygons across its untagged edges) and are resolved as one *unit*, their coverages summed
//! — Crow's pointer fix for creases. For each unit:
//! - nothing nearer covers any of its sub-samples: it keeps its exact `F`;
//! - it covers the whole footprint and everything nearer lies wholly in front of it: it takes
//!   exactly the weight left over (`1 − Σ` of the nearer weights): a surface behind an edge;
//! - otherwise it takes `F` times the weighted fraction of its mask left visible.
//!
//! A shaded fragment's first moment `M` ([`Layer::shade`]) is scaled by the same fraction
//! (exact where it is wholly visible, an estimate where it is partly hidden); a lone surface
//! over the whole footprint behind the others takes minus the moment of what they took.
//!
//! Visibility of sub-samples is decided front to back by mask words when the depth ranges of
//! overlapping fragments do not interleave, and per sub-sample with each fragment's depth
//! plane when they do (interpenetrating surfaces cross inside the pixel). The tail
//! ([`super::tail`]) and the background take what the kept fragments leave ([`super::band`]).

use glam::{DVec2, Vec3};

use super::fragment::Layer;

/// The sub-sample positions of a mask and the filter weight of each.
pub trait SampleWeights {
    /// `u64` words per mask.
    fn words(&self) -> usize;
    /// Offset `(dx, dy)` of sub-sample `bit` from the pixel centre, pixels.
    fn offset(&self, bit: usize) -> (f32, f32);
    /// Filter weight of the sub-samples set in `mask`.
    fn weight(&self, mask: &[u64]) -> f64;
    /// Weight of the whole footprint.
    fn total(&self) -> f64;
    /// Radius of the footprint, pixels.
    fn radius(&self) -> f32;
}

/// How far the summed `F` of a unit may fall short of the footprint's weight for the unit to
/// count as covering it: the `f32` rounding of a few fragments' `F`, not a sliver (a
/// polygon's corner that cuts `10⁻⁵` of the footprint off is not the whole footprint).
const FULL_TOLERANCE: f64 = 1e-6;

/// Reusable buffers for [`resolve`], so that resolving allocates nothing per record.
#[derive(Default)]
pub struct Scratch {
    unit_of: Vec<usize>,
    unit_first: Vec<usize>,
    unit_masks: Vec<u64>,
    visible: Vec<u64>,
    covered: Vec<u64>,
}

impl Scratch {
    /// Bytes held.
    pub fn bytes(&self) -> usize {
        (self.unit_of.capacity() + self.unit_first.capacity()) * std::mem::size_of::<usize>()
            + (self.unit_masks.capacity() + self.visible.capacity() + self.covered.capacity()) * 8
    }
}

/// Resolves the kept fragments of one record: their colour (Σ weight · colour) and the weight
/// they take. `fragments` are sorted nearest first, `masks` holds `samples.words()` words per
/// fragment; `per_sample_depth` uses the fragments' depth planes where depths interleave.
pub fn resolve(
    fragments: &[Layer],
    masks: &[u64],
    samples: &impl SampleWeights,
    per_sample_depth: bool,
    scratch: &mut Scratch,
) -> (Vec3, f64) {
    let w = samples.words();
    let n = fragments.len();
    let mask = |i: usize| &masks[i * w..(i + 1) * w];

    // 1. Units: same surface, pairwise disjoint masks (greedy, in order).
    scratch.unit_of.clear();
    scratch.unit_first.clear();
    scratch.unit_masks.clear();
    for i in 0..n {
        let m = mask(i);
        let surface = fragments[i].surface;
        let joined = (0..scratch.unit_first.len()).find(|&u| {
            fragments[scratch.unit_first[u]].surface == surface
                && disjoint(&scratch.unit_masks[u * w..(u + 1) * w], m)
        });
        let u = joined.unwrap_or_else(|| {
            scratch.unit_first.push(i);
            scratch.unit_masks.extend(std::iter::repeat_n(0, w));
            scratch.unit_first.len() - 1
        });
        scratch.unit_of.push(u);
        or_into(&mut scratch.unit_masks[u * w..(u + 1) * w], m);
    }

    // 2. Visible sub-samples per fragment.
    scratch.visible.clear();
    scratch.visible.resize(n * w, 0);
    let interleaved = per_sample_depth && depths_interleave(fragments, masks, w, samples.radius());
    if interleaved {
        let bits = w * 64;
        for bit in 0..bits {
            let (word, b) = (bit / 64, bit % 64);
            let (dx, dy) = samples.offset(bit);
            let mut best: Option<(f32, usize)> = None;
            for i in 0..n {
                if masks[i * w + word] >> b & 1 == 1 {
                    let z = fragments[i].depth_at(dx, dy);
                    if best.is_none_or(|(bz, _)| z < bz) {
                        best = Some((z, i));
                    }
                }
            }
            if let Some((_, i)) = best {
                scratch.visible[i * w + word] |= 1 << b;
            }
        }
    } else {
        scratch.covered.clear();
        scratch.covered.resize(w, 0);
        for i in 0..n {
            for k in 0..w {
                let m = masks[i * w + k];
                scratch.visible[i * w + k] = m & !scratch.covered[k];
                scratch.covered[k] |= m;
            }
        }
    }

    // 3. Weights, unit by unit in order of their nearest member.
    let total = samples.total();
    let mut taken = 0.0f64;
    // The first moment of what the units taken so far cover (exact shading, see below).
    let mut taken_moment = DVec2::ZERO;
    let mut color = Vec3::ZERO;
    for (u, &first) in scratch.unit_first.iter().enumerate() {
        let mut unit_f = 0.0f64;
        let mut unit_color = Vec3::ZERO;
        let mut unit_moment = DVec2::ZERO;
        let mut share_sum = 0.0f64;
        let mut all_visible = true;
        let mut members = 0;
        for j in (first..n).filter(|&j| scratch.unit_of[j] == u) {
            let m = mask(j);
            let v = &scratch.visible[j * w..(j + 1) * w];
            let f = f64::from(fragments[j].coverage);
            unit_f += f;
            members += 1;
            // The visible fraction scales `F` and the first moment alike.
            let (share, moment) = if m == v {
                (f, fragments[j].moment)
            } else {
                all_visible = false;
                let wm = samples.weight(m);
                if wm == 0.0 {
                    (0.0, DVec2::ZERO)
                } else {
                    let fraction = samples.weight(v) / wm;
                    (f * fraction, fragments[j].moment * fraction)
                }
            };
            share_sum += share;
            unit_moment += moment;
            unit_color += fragments[j].shade(share, moment);
        }
        let unit_mask = &scratch.unit_masks[u * w..(u + 1) * w];
        let full = (samples.weight(unit_mask) - total).abs() < 1e-9
            && (unit_f - total).abs() < FULL_TOLERANCE;
        let weight = if all_visible {
            unit_f
        } else if full && !interleaved {
            (total - taken).max(0.0)
        } else {
            share_sum
        };
        let behind = full && !interleaved && !all_visible;
        if behind && members == 1 && fragments[first].is_shaded() {
            // One surface over the whole footprint behind the units taken: what they leave,
            // whose first moment is minus theirs (the whole footprint's is zero).
            unit_moment = -taken_moment;
            color += fragments[first].shade(weight, unit_moment);
        } else if share_sum != 0.0 {
            color += unit_color * (weight / share_sum) as f32;
            unit_moment *= weight / share_sum;
        } else if weight != 0.0 {
            // Hidden at every sub-sample yet an exact remainder is left: nearest member's colour.
            color += fragments[first].color * weight as f32;
        }
        taken += weight;
        taken_moment += unit_moment;
    }

    (color, taken)
}

fn disjoint(a: &[u64], b: &[u64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x & y == 0)
}

fn or_into(dst: &mut [u64], src: &[u64]) {
    dst.iter_mut().zip(src).for_each(|(d, s)| *d |= s);
}

/// True when two fragments whose masks meet have depth ranges over the footprint that
/// overlap in the opposite order to their sort order (so the order may flip inside).
fn depths_interleave(fragments: &[Layer], masks: &[u64], w: usize, r: f32) -> bool {
    let range = |f: &Layer| {
        let spread = (f.dz_dx.abs() + f.dz_dy.abs()) * r;
        (f.depth - spread, f.depth + spread)
    };
    for i in 0..fragments.len() {
        let (_, far_i) = range(&fragments[i]);
        for j in i + 1..fragments.len() {
            let (near_j, _) = range(&fragments[j]);
            if near_j < far_i && !disjoint(&masks[i * w..(i + 1) * w], &masks[j * w..(j + 1) * w]) {
                return true;
            }
        }
    }
    false
}
