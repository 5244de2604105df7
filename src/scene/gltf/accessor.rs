//! Accessors: buffer views and element ranges checked with overflow-checked arithmetic before
//! anything is allocated, components decoded with glTF's normalization rules, byte strides
//! honoured, sparse substitution applied.

use gltf::json;
use gltf::json::accessor::{ComponentType, Type};
use gltf::json::mesh::Semantic;
use gltf::json::validation::Checked;

use super::{GltfError, Loader};

/// Which accessor encodings a use accepts.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Use {
    Position,
    Normal,
    Color,
    TexCoord,
    Indices,
}

impl Use {
    pub(super) fn name(self) -> &'static str {
        match self {
            Self::Position => "POSITION",
            Self::Normal => "NORMAL",
            Self::Color => "COLOR_0",
            Self::TexCoord => "TEXCOORD",
            Self::Indices => "indices",
        }
    }

    pub(super) fn expected(self) -> &'static str {
        match self {
            Self::Position | Self::Normal => "VEC3 of FLOAT",
            Self::Color => "VEC3 or VEC4 of FLOAT, normalized UNSIGNED_BYTE or UNSIGNED_SHORT",
            Self::TexCoord => "VEC2 of FLOAT, normalized UNSIGNED_BYTE or UNSIGNED_SHORT",
            Self::Indices => "SCALAR of UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT",
        }
    }

    pub(super) fn accepts(self, ty: Type, c: ComponentType, normalized: bool) -> bool {
        use ComponentType::{F32, U8, U16, U32};
        match self {
            Self::Position | Self::Normal => ty == Type::Vec3 && c == F32,
            Self::Color => {
                matches!(ty, Type::Vec3 | Type::Vec4)
                    && (c == F32 || (normalized && matches!(c, U8 | U16)))
            }
            Self::TexCoord => {
                ty == Type::Vec2 && (c == F32 || (normalized && matches!(c, U8 | U16)))
            }
            Self::Indices => ty == Type::Scalar && !normalized && matches!(c, U8 | U16 | U32),
        }
    }
}

pub(super) fn type_name(ty: Type) -> &'static str {
    match ty {
        Type::Scalar => "SCALAR",
        Type::Vec2 => "VEC2",
        Type::Vec3 => "VEC3",
        Type::Vec4 => "VEC4",
        Type::Mat2 => "MAT2",
        Type::Mat3 => "MAT3",
        Type::Mat4 => "MAT4",
    }
}

pub(super) fn component_name(c: ComponentType) -> &'static str {
    match c {
        ComponentType::I8 => "BYTE",
        ComponentType::U8 => "UNSIGNED_BYTE",
        ComponentType::I16 => "SHORT",
        ComponentType::U16 => "UNSIGNED_SHORT",
        ComponentType::U32 => "UNSIGNED_INT",
        ComponentType::F32 => "FLOAT",
    }
}

pub(super) fn component_size(c: ComponentType) -> usize {
    match c {
        ComponentType::I8 | ComponentType::U8 => 1,
        ComponentType::I16 | ComponentType::U16 => 2,
        ComponentType::U32 | ComponentType::F32 => 4,
    }
}

/// Decodes one component (little endian, `bytes.len() == component_size(c)`), applying the
/// glTF normalization rules.
pub(super) fn decode_component(bytes: &[u8], c: ComponentType, normalized: bool) -> f64 {
    let mut b = [0u8; 4];
    b[..bytes.len()].copy_from_slice(bytes);
    match (c, normalized) {
        (ComponentType::F32, _) => f64::from(f32::from_le_bytes(b)),
        (ComponentType::I8, false) => f64::from(b[0] as i8),
        (ComponentType::I8, true) => (f64::from(b[0] as i8) / 127.0).max(-1.0),
        (ComponentType::U8, false) => f64::from(b[0]),
        (ComponentType::U8, true) => f64::from(b[0]) / 255.0,
        (ComponentType::I16, false) => f64::from(i16::from_le_bytes([b[0], b[1]])),
        (ComponentType::I16, true) => {
            (f64::from(i16::from_le_bytes([b[0], b[1]])) / 32767.0).max(-1.0)
        }
        (ComponentType::U16, false) => f64::from(u16::from_le_bytes([b[0], b[1]])),
        (ComponentType::U16, true) => f64::from(u16::from_le_bytes([b[0], b[1]])) / 65535.0,
        (ComponentType::U32, false) => f64::from(u32::from_le_bytes(b)),
        (ComponentType::U32, true) => f64::from(u32::from_le_bytes(b)) / f64::from(u32::MAX),
    }
}

impl Loader<'_> {
    /// The bytes of buffer view `v`, checked against its buffer.
    pub(super) fn view(&self, v: usize, what: &str) -> Result<&[u8], GltfError> {
        let view = self
            .root
            .buffer_views
            .get(v)
            .ok_or_else(|| self.invalid(format!("{what}: bufferView {v} does not exist")))?;
        let b = view.buffer.value();
        let data = self
            .buffers
            .get(b)
            .ok_or_else(|| self.invalid(format!("bufferView {v}: buffer {b} does not exist")))?;
        let declared = self.root.buffers.get(b).map_or(0, |b| b.byte_length.0);
        let start = view.byte_offset.map_or(0, |o| o.0);
        let end = start.saturating_add(view.byte_length.0);
        if end > declared {
            return Err(GltfError::OutOfBounds {
                file: self.file.to_owned(),
                what: format!("bufferView {v}"),
                within: format!("buffer {b}"),
                needed: end,
                got: declared,
            });
        }
        // `end <= declared <= data.len()` (checked when the buffer was loaded).
        data.get(start as usize..end as usize)
            .ok_or_else(|| self.invalid(format!("bufferView {v} exceeds buffer {b}")))
    }

    /// Checks that `count` elements of `elem` bytes, `stride` apart, from `offset` fit in `len`.
    pub(super) fn check_range(
        &self,
        what: &str,
        within: String,
        (offset, stride, elem, count): (u64, u64, u64, u64),
        len: usize,
    ) -> Result<(), GltfError> {
        if count == 0 {
            return Ok(());
        }
        let needed = (count - 1)
            .checked_mul(stride)
            .and_then(|s| s.checked_add(offset))
            .and_then(|s| s.checked_add(elem))
            .unwrap_or(u64::MAX);
        if needed > len as u64 {
            return Err(GltfError::OutOfBounds {
                file: self.file.to_owned(),
                what: what.to_owned(),
                within,
                needed,
                got: len as u64,
            });
        }
        Ok(())
    }

    /// Decodes accessor `index` for `usage`: `(components per element, count × components
    /// values)`, normalized integers mapped to floats, sparse substitution applied.
    ///
    /// With `expected`, an accessor of another count is refused before anything is allocated.
    pub(super) fn read(
        &self,
        index: usize,
        usage: Use,
        expected: Option<usize>,
    ) -> Result<(usize, Vec<f64>), GltfError> {
        let what = format!("{} accessor {index}", usage.name());
        let acc = self
            .root
            .accessors
            .get(index)
            .ok_or_else(|| self.invalid(format!("{what} does not exist")))?;
        let (Checked::Valid(ty), Checked::Valid(component)) = (acc.type_, acc.component_type)
        else {
            return Err(self.invalid(format!("{what} has an invalid type")));
        };
        let c = component.0;
        if !usage.accepts(ty, c, acc.normalized) {
            return Err(GltfError::WrongAccessorType {
                file: self.file.to_owned(),
                semantic: usage.name(),
                accessor: index,
                found: format!(
                    "{} of {}{}",
                    type_name(ty),
                    if acc.normalized { "normalized " } else { "" },
                    component_name(c)
                ),
                expected: usage.expected(),
            });
        }
        // Accepted types are SCALAR or VECn: elements are `dims` packed components.
        let dims = ty.multiplicity();
        let csize = component_size(c);
        let elem = dims * csize;
        let count = usize::try_from(acc.count.0)
            .map_err(|_| self.invalid(format!("{what}: count {} is too large", acc.count.0)))?;
        if let Some(n) = expected
            && n != count
        {
            return Err(self.invalid(format!("{what} has {count} elements but POSITION has {n}")));
        }
        let total = count
            .checked_mul(dims)
            .ok_or_else(|| self.invalid(format!("{what}: count {count} is too large")))?;
        // All ranges are checked before anything is allocated.
        let dense = match acc.buffer_view {
            Some(v) => {
                let bytes = self.view(v.value(), &what)?;
                let stride = match self
                    .root
                    .buffer_views
                    .get(v.value())
                    .and_then(|v| v.byte_stride)
                {
                    Some(s) if s.0 < elem => {
                        return Err(self.invalid(format!(
                            "{what}: byteStride {} is shorter than an element ({elem} bytes)",
                            s.0
                        )));
                    }
                    Some(s) => s.0,
                    None => elem,
                };
                let offset = acc.byte_offset.map_or(0, |o| o.0);
                self.check_range(
                    &what,
                    format!("bufferView {}", v.value()),
                    (offset, stride as u64, elem as u64, count as u64),
                    bytes.len(),
                )?;
                // In range: offset + (count − 1)·stride + elem ≤ bytes.len().
                Some((bytes, offset as usize, stride))
            }
            None => None,
        };
        let sparse = match &acc.sparse {
            Some(sparse) => {
                let n = sparse.count.0;
                if n > acc.count.0 {
                    return Err(self.invalid(format!(
                        "{what}: sparse count {n} exceeds the accessor count {count}"
                    )));
                }
                let Checked::Valid(ic) = sparse.indices.component_type else {
                    return Err(self.invalid(format!("{what}: invalid sparse index type")));
                };
                let isize = component_size(ic.0);
                let iview = sparse.indices.buffer_view.value();
                let ibytes = self.view(iview, &what)?;
                let ioff = sparse.indices.byte_offset.0;
                let vview = sparse.values.buffer_view.value();
                let vbytes = self.view(vview, &what)?;
                let voff = sparse.values.byte_offset.0;
                let range = (ioff, isize as u64, isize as u64, n);
                let within = |v: usize| format!("bufferView {v}");
                self.check_range(
                    &format!("{what} (sparse indices)"),
                    within(iview),
                    range,
                    ibytes.len(),
                )?;
                let range = (voff, elem as u64, elem as u64, n);
                self.check_range(
                    &format!("{what} (sparse values)"),
                    within(vview),
                    range,
                    vbytes.len(),
                )?;
                // In range, and n ≤ count: the casts below are lossless.
                Some((
                    n as usize,
                    ic.0,
                    (ibytes, ioff as usize),
                    (vbytes, voff as usize),
                ))
            }
            None => None,
        };
        let decode = |bytes: &[u8], at: usize, dst: &mut [f64]| {
            for (k, v) in dst.iter_mut().enumerate() {
                let s = at + k * csize;
                *v = decode_component(&bytes[s..s + csize], c, acc.normalized);
            }
        };
        let mut out = vec![0.0; total];
        if let Some((bytes, offset, stride)) = dense {
            for (i, dst) in out.chunks_exact_mut(dims).enumerate() {
                decode(bytes, offset + i * stride, dst);
            }
        }
        if let Some((n, ic, (ibytes, ioff), (vbytes, voff))) = sparse {
            let isize = component_size(ic);
            for k in 0..n {
                let at = ioff + k * isize;
                let target = decode_component(&ibytes[at..at + isize], ic, false) as u64;
                if target >= count as u64 {
                    return Err(GltfError::IndexOutOfRange {
                        file: self.file.to_owned(),
                        what: format!("{what}, sparse entry {k}"),
                        index: target,
                        count: count as u64,
                    });
                }
                let t = target as usize * dims;
                decode(vbytes, voff + k * elem, &mut out[t..t + dims]);
            }
        }
        Ok((dims, out))
    }

    /// Reads the attribute `semantic` of `prim` if present, checking its count and finiteness.
    pub(super) fn attribute(
        &self,
        what: &str,
        prim: &json::mesh::Primitive,
        semantic: Semantic,
        usage: Use,
        vertices: Option<usize>,
    ) -> Result<Option<(usize, Vec<f64>)>, GltfError> {
        let Some(index) = prim.attributes.get(&Checked::Valid(semantic)) else {
            return Ok(None);
        };
        let (dims, values) = self.read(index.value(), usage, vertices)?;
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(GltfError::NonFinite {
                file: self.file.to_owned(),
                what: format!("{what}: {} accessor {}", usage.name(), index.value()),
                element: k / dims,
            });
        }
        Ok(Some((dims, values)))
    }
}
