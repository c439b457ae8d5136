//! The binary model file: versioned, little-endian, CRC-32 checked, written
//! into and parsed from plain byte slices without allocation (`no_std`).
//!
//! Layout: `b"HOOGROM\0"`, format version `u16` (= [`FORMAT_VERSION`]), a
//! reserved `u16` (0), payload length `u32`, the payload, and the CRC-32
//! (IEEE) of everything before it as `u32`. Strings are `u16` length + UTF-8;
//! counts are `u8`; numbers are `f64`. The payload holds the provenance, the
//! parameters with their box, then per group its outputs, centring, scaling,
//! held-out RMSE, POD modes, basis terms and coefficients. A parameter's role
//! byte holds bit 0 = blast rate, bit 1 = logarithmic coordinate; an
//! output's kind byte bit 0 = profile, bit 1 = fitted in `ln y` (files
//! written before these bits existed never set bit 1, so they read the same).
//!
//! Owns: `Model::write_to`, `Model::encoded_len`, `Model::from_bytes` and
//! the validation of everything read (capacities, finite numbers, a box with
//! min < max, contiguous outputs). Must not: panic on any input (a truncated,
//! corrupted or hostile file is an error naming the byte offset and field).

use core::fmt;

use crate::model::{
    Group, MAX_GROUPS, MAX_OUTPUTS, MAX_PARAMS, MAX_RANK, MAX_TERMS, MAX_VALUES, Model,
    ModelProvenance, Name, OutputConstraint, OutputInfo, ParamInfo,
};
use crate::terms::{MAX_DEGREE, TermKind, Terms};

/// First 8 bytes of every model file.
pub const MAGIC: [u8; 8] = *b"HOOGROM\0";
/// Version of the layout this crate writes and reads.
pub const FORMAT_VERSION: u16 = 1;
const HEADER_LEN: usize = 16;

/// What is wrong with a model file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FileProblem {
    /// The file ends before this field.
    Truncated,
    /// Not a hoogoven model file.
    BadMagic,
    /// A layout version this build does not read.
    UnsupportedVersion(u16),
    /// The header's payload length disagrees with the file size.
    LengthMismatch {
        /// Length in the header + header + checksum [bytes].
        expected: usize,
        /// Actual length [bytes].
        actual: usize,
    },
    /// The checksum does not match: the file is corrupted.
    Checksum {
        /// Stored CRC-32.
        stored: u32,
        /// CRC-32 of the bytes.
        computed: u32,
    },
    /// A count exceeds the evaluator's capacity.
    TooMany {
        /// The count read.
        value: usize,
        /// The capacity.
        max: usize,
    },
    /// A number is NaN, infinite or out of its valid range.
    BadNumber(f64),
    /// A code (enum tag) is not one this build knows.
    BadCode(u8),
    /// A string is not UTF-8 or is too long for its field.
    BadString,
    /// Bytes left over after the payload.
    TrailingBytes,
    /// The buffer given to `write_to` is too small: this many bytes needed.
    BufferTooSmall(usize),
    /// The model holds something the format cannot store (e.g. a name
    /// longer than its field).
    Unencodable,
}

/// A model file that could not be read or written.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FileError {
    /// Byte offset where the problem was found.
    pub offset: usize,
    /// Field being read.
    pub field: &'static str,
    /// What is wrong.
    pub problem: FileProblem,
}

impl fmt::Display for FileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "byte {}: {}: ", self.offset, self.field)?;
        match self.problem {
            FileProblem::Truncated => write!(f, "file ends here (truncated model file)"),
            FileProblem::BadMagic => write!(f, "not a hoogoven model file (magic bytes differ)"),
            FileProblem::UnsupportedVersion(v) => {
                write!(
                    f,
                    "format version {v}; this build reads version {FORMAT_VERSION}"
                )
            }
            FileProblem::LengthMismatch { expected, actual } => {
                write!(f, "header says {expected} bytes, file has {actual}")
            }
            FileProblem::Checksum { stored, computed } => {
                write!(
                    f,
                    "checksum {stored:08x} stored, {computed:08x} computed: the file is corrupted"
                )
            }
            FileProblem::TooMany { value, max } => write!(f, "{value} exceeds the capacity {max}"),
            FileProblem::BadNumber(v) => write!(f, "invalid number {v}"),
            FileProblem::BadCode(c) => write!(f, "unknown code {c}"),
            FileProblem::BadString => write!(f, "not UTF-8 or too long"),
            FileProblem::TrailingBytes => write!(f, "bytes left after the payload"),
            FileProblem::BufferTooSmall(n) => write!(f, "buffer too small; {n} bytes needed"),
            FileProblem::Unencodable => write!(f, "cannot be stored in the model file format"),
        }
    }
}

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320).
pub fn crc32(bytes: &[u8]) -> u32 {
    const TABLE: [u32; 256] = {
        let mut t = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
                k += 1;
            }
            t[i] = c;
            i += 1;
        }
        t
    };
    let mut c = 0xFFFF_FFFFu32;
    for &b in bytes {
        c = TABLE[((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8);
    }
    c ^ 0xFFFF_FFFF
}

/// Writes into a slice, counting the bytes it would need when it runs out.
struct Writer<'a> {
    buf: &'a mut [u8],
    pos: usize,
}

impl Writer<'_> {
    fn bytes(&mut self, b: &[u8]) {
        if let Some(dst) = self.buf.get_mut(self.pos..self.pos + b.len()) {
            dst.copy_from_slice(b);
        }
        self.pos += b.len();
    }
    fn u8(&mut self, v: usize) -> Result<(), FileError> {
        let b = u8::try_from(v).map_err(|_| self.unencodable("count"))?;
        self.bytes(&[b]);
        Ok(())
    }
    fn f64(&mut self, v: f64) {
        self.bytes(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        for &x in v {
            self.f64(x);
        }
    }
    fn str(&mut self, s: &str) -> Result<(), FileError> {
        let n = u16::try_from(s.len()).map_err(|_| self.unencodable("string"))?;
        self.bytes(&n.to_le_bytes());
        self.bytes(s.as_bytes());
        Ok(())
    }
    fn unencodable(&self, field: &'static str) -> FileError {
        FileError {
            offset: self.pos,
            field,
            problem: FileProblem::Unencodable,
        }
    }
}

/// Reads from a slice; every read names its field for the error.
struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn err(&self, field: &'static str, problem: FileProblem) -> FileError {
        FileError {
            offset: self.pos,
            field,
            problem,
        }
    }
    fn take(&mut self, n: usize, field: &'static str) -> Result<&'a [u8], FileError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        match end {
            Some(e) => {
                let s = &self.buf[self.pos..e];
                self.pos = e;
                Ok(s)
            }
            None => Err(self.err(field, FileProblem::Truncated)),
        }
    }
    fn u8(&mut self, field: &'static str) -> Result<u8, FileError> {
        Ok(self.take(1, field)?[0])
    }
    fn count(&mut self, field: &'static str, max: usize) -> Result<usize, FileError> {
        let v = self.u8(field)? as usize;
        if v > max {
            self.pos -= 1;
            return Err(self.err(field, FileProblem::TooMany { value: v, max }));
        }
        Ok(v)
    }
    fn f64_any(&mut self, field: &'static str) -> Result<f64, FileError> {
        let b = self.take(8, field)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(f64::from_le_bytes(a))
    }
    fn f64(&mut self, field: &'static str) -> Result<f64, FileError> {
        let v = self.f64_any(field)?;
        if !v.is_finite() {
            self.pos -= 8;
            return Err(self.err(field, FileProblem::BadNumber(v)));
        }
        Ok(v)
    }
    fn f64s(&mut self, out: &mut [f64], field: &'static str) -> Result<(), FileError> {
        for x in out {
            *x = self.f64(field)?;
        }
        Ok(())
    }
    fn str<const N: usize>(
        &mut self,
        field: &'static str,
    ) -> Result<heapless::String<N>, FileError> {
        let lb = self.take(2, field)?;
        let n = u16::from_le_bytes([lb[0], lb[1]]) as usize;
        let start = self.pos;
        let b = self.take(n, field)?;
        let s = core::str::from_utf8(b).map_err(|_| FileError {
            offset: start,
            field,
            problem: FileProblem::BadString,
        })?;
        let mut out = heapless::String::new();
        out.push_str(s).map_err(|_| FileError {
            offset: start,
            field,
            problem: FileProblem::BadString,
        })?;
        Ok(out)
    }
}

fn constraint_code(c: OutputConstraint) -> usize {
    match c {
        OutputConstraint::None => 0,
        OutputConstraint::Nonnegative => 1,
        OutputConstraint::Share => 2,
        OutputConstraint::MonotoneInBlastRate => 3,
    }
}

impl Model {
    /// Bytes the model file of this model takes.
    pub fn encoded_len(&self) -> Result<usize, FileError> {
        match self.write_to(&mut []) {
            Ok(n) => Ok(n),
            Err(FileError {
                problem: FileProblem::BufferTooSmall(n),
                ..
            }) => Ok(n),
            Err(e) => Err(e),
        }
    }

    /// Writes the model file into `buf`; returns the bytes written, or
    /// `BufferTooSmall(needed)`.
    pub fn write_to(&self, buf: &mut [u8]) -> Result<usize, FileError> {
        let mut w = Writer { buf, pos: 0 };
        w.bytes(&MAGIC);
        w.bytes(&FORMAT_VERSION.to_le_bytes());
        w.bytes(&0u16.to_le_bytes());
        w.bytes(&0u32.to_le_bytes()); // payload length, patched below
        let p = &self.provenance;
        for s in [
            p.dataset_hash.as_str(),
            p.base_scene.as_str(),
            p.base_scene_hash.as_str(),
            p.plan.as_str(),
            p.plan_hash.as_str(),
            p.hoogoven_version.as_str(),
        ] {
            w.str(s)?;
        }
        w.bytes(&p.n_runs.to_le_bytes());
        w.u8(self.params.len())?;
        for q in &self.params {
            w.str(&q.name)?;
            w.str(&q.units)?;
            w.f64(q.min);
            w.f64(q.max);
            w.u8(q.blast_rate as usize | (q.log as usize) << 1)?;
        }
        w.u8(self.groups.len())?;
        for g in &self.groups {
            w.str(&g.name)?;
            w.u8(g.outputs.len())?;
            for o in &g.outputs {
                w.str(&o.name)?;
                w.str(&o.units)?;
                w.u8(o.profile as usize | (o.log as usize) << 1)?;
                w.u8(o.offset)?;
                w.u8(o.len)?;
                w.u8(constraint_code(o.constraint))?;
                w.f64(o.lower);
                w.f64(o.upper);
            }
            let n = g.n_values;
            w.u8(n)?;
            w.f64s(&g.mean[..n]);
            w.f64s(&g.scale[..n]);
            w.f64s(&g.rmse[..n]);
            w.f64(g.ridge);
            w.u8(g.rank)?;
            for k in 0..g.rank {
                w.f64s(&g.basis[k][..n]);
            }
            let t = &g.terms;
            w.u8(match t.kind {
                TermKind::Legendre => 0,
                TermKind::Gaussian => 1,
            })?;
            w.u8(t.n_terms)?;
            match t.kind {
                TermKind::Legendre => {
                    w.u8(t.degree)?;
                    for j in 0..t.n_terms {
                        w.bytes(&t.exps[j][..self.params.len()]);
                    }
                }
                TermKind::Gaussian => {
                    w.f64(t.width);
                    for j in (1 + self.params.len())..t.n_terms {
                        w.f64s(&t.centers[j][..self.params.len()]);
                    }
                }
            }
            for k in 0..g.rank {
                w.f64s(&g.coef[k][..t.n_terms]);
            }
        }
        let payload = w.pos - HEADER_LEN;
        let payload = u32::try_from(payload).map_err(|_| w.unencodable("payload"))?;
        let total = w.pos + 4;
        if total > w.buf.len() {
            return Err(FileError {
                offset: 0,
                field: "buffer",
                problem: FileProblem::BufferTooSmall(total),
            });
        }
        w.buf[12..16].copy_from_slice(&payload.to_le_bytes());
        let crc = crc32(&w.buf[..w.pos]);
        w.bytes(&crc.to_le_bytes());
        Ok(total)
    }

    /// Parses and validates a model file.
    pub fn from_bytes(bytes: &[u8]) -> Result<Model, FileError> {
        let mut r = Reader { buf: bytes, pos: 0 };
        if r.take(8, "magic")? != MAGIC {
            r.pos = 0;
            return Err(r.err("magic", FileProblem::BadMagic));
        }
        let v = r.take(2, "version")?;
        let version = u16::from_le_bytes([v[0], v[1]]);
        if version != FORMAT_VERSION {
            r.pos -= 2;
            return Err(r.err("version", FileProblem::UnsupportedVersion(version)));
        }
        r.take(2, "reserved")?;
        let l = r.take(4, "payload length")?;
        let payload = u32::from_le_bytes([l[0], l[1], l[2], l[3]]) as usize;
        let expected = HEADER_LEN + payload + 4;
        if expected != bytes.len() {
            return Err(r.err(
                "payload length",
                FileProblem::LengthMismatch {
                    expected,
                    actual: bytes.len(),
                },
            ));
        }
        let body = &bytes[..HEADER_LEN + payload];
        let c = &bytes[HEADER_LEN + payload..];
        let stored = u32::from_le_bytes([c[0], c[1], c[2], c[3]]);
        let computed = crc32(body);
        if stored != computed {
            return Err(FileError {
                offset: HEADER_LEN + payload,
                field: "checksum",
                problem: FileProblem::Checksum { stored, computed },
            });
        }
        let mut r = Reader {
            buf: body,
            pos: HEADER_LEN,
        };
        let mut provenance = ModelProvenance {
            dataset_hash: r.str("provenance.dataset_hash")?,
            base_scene: r.str("provenance.base_scene")?,
            base_scene_hash: r.str("provenance.base_scene_hash")?,
            plan: r.str("provenance.plan")?,
            plan_hash: r.str("provenance.plan_hash")?,
            hoogoven_version: r.str("provenance.hoogoven_version")?,
            n_runs: 0,
        };
        let n = r.take(4, "provenance.n_runs")?;
        provenance.n_runs = u32::from_le_bytes([n[0], n[1], n[2], n[3]]);
        let n_params = r.count("n_params", MAX_PARAMS)?;
        if n_params == 0 {
            return Err(r.err(
                "n_params",
                FileProblem::TooMany {
                    value: 0,
                    max: MAX_PARAMS,
                },
            ));
        }
        let mut params = heapless::Vec::new();
        for _ in 0..n_params {
            let name: Name = r.str("param.name")?;
            let units: Name = r.str("param.units")?;
            let min = r.f64("param.min")?;
            let max = r.f64("param.max")?;
            if !(min < max) {
                return Err(r.err("param.max", FileProblem::BadNumber(max)));
            }
            let role = r.u8("param.role")?;
            if role > 3 {
                return Err(r.err("param.role", FileProblem::BadCode(role)));
            }
            if role & 2 != 0 && !(min > 0.0) {
                return Err(r.err("param.min", FileProblem::BadNumber(min)));
            }
            let _ = params.push(ParamInfo {
                name,
                units,
                min,
                max,
                blast_rate: role & 1 != 0,
                log: role & 2 != 0,
            });
        }
        let n_groups = r.count("n_groups", MAX_GROUPS)?;
        let mut model = Model {
            params,
            groups: heapless::Vec::new(),
            provenance,
        };
        for _ in 0..n_groups {
            let g = read_group(&mut r, n_params)?;
            let _ = model.groups.push(g);
        }
        if r.pos != body.len() {
            return Err(r.err("end of payload", FileProblem::TrailingBytes));
        }
        Ok(model)
    }
}

fn read_group(r: &mut Reader<'_>, n_params: usize) -> Result<Group, FileError> {
    let name: Name = r.str("group.name")?;
    let n_outputs = r.count("group.n_outputs", MAX_OUTPUTS)?;
    let mut outputs: heapless::Vec<OutputInfo, MAX_OUTPUTS> = heapless::Vec::new();
    let mut next = 0;
    for _ in 0..n_outputs {
        let name: Name = r.str("output.name")?;
        let units: Name = r.str("output.units")?;
        let profile = r.u8("output.kind")?;
        if profile > 3 {
            return Err(r.err("output.kind", FileProblem::BadCode(profile)));
        }
        let offset = r.count("output.offset", MAX_VALUES)?;
        if offset != next {
            return Err(r.err("output.offset", FileProblem::BadNumber(offset as f64)));
        }
        let len = r.count("output.len", MAX_VALUES)?;
        if len == 0 || offset + len > MAX_VALUES {
            return Err(r.err("output.len", FileProblem::BadNumber(len as f64)));
        }
        next = offset + len;
        let code = r.u8("output.constraint")?;
        let constraint = match code {
            0 => OutputConstraint::None,
            1 => OutputConstraint::Nonnegative,
            2 => OutputConstraint::Share,
            3 => OutputConstraint::MonotoneInBlastRate,
            c => return Err(r.err("output.constraint", FileProblem::BadCode(c))),
        };
        let lower = r.f64_any("output.lower")?;
        let upper = r.f64_any("output.upper")?;
        if lower.is_infinite() || upper.is_infinite() {
            return Err(r.err("output.bounds", FileProblem::BadNumber(f64::INFINITY)));
        }
        let _ = outputs.push(OutputInfo {
            name,
            units,
            profile: profile & 1 != 0,
            offset,
            len,
            constraint,
            lower,
            upper,
            log: profile & 2 != 0,
        });
    }
    let n = r.count("group.n_values", MAX_VALUES)?;
    if n != next || n == 0 {
        return Err(r.err("group.n_values", FileProblem::BadNumber(n as f64)));
    }
    let placeholder = Terms::legendre(1, 0).ok_or(r.err("terms", FileProblem::Unencodable))?;
    let mut g = Group::empty(placeholder);
    g.name = name;
    g.outputs = outputs;
    g.n_values = n;
    r.f64s(&mut g.mean[..n], "group.mean")?;
    r.f64s(&mut g.scale[..n], "group.scale")?;
    if let Some(&s) = g.scale[..n].iter().find(|&&s| !(s > 0.0)) {
        return Err(r.err("group.scale", FileProblem::BadNumber(s)));
    }
    r.f64s(&mut g.rmse[..n], "group.rmse")?;
    if let Some(&e) = g.rmse[..n].iter().find(|&&e| e < 0.0) {
        return Err(r.err("group.rmse", FileProblem::BadNumber(e)));
    }
    g.ridge = r.f64("group.ridge")?;
    g.rank = r.count("group.rank", MAX_RANK)?;
    for k in 0..g.rank {
        r.f64s(&mut g.basis[k][..n], "group.basis")?;
    }
    let kind = r.u8("terms.kind")?;
    let n_terms = r.count("terms.n_terms", MAX_TERMS)?;
    let terms = match kind {
        0 => {
            let degree = r.count("terms.degree", MAX_DEGREE)?;
            let mut t = Terms::legendre(1, 0).ok_or(r.err("terms", FileProblem::Unencodable))?;
            t.n_params = n_params;
            t.degree = degree;
            t.n_terms = n_terms;
            for j in 0..n_terms {
                let e = r.take(n_params, "terms.exps")?;
                let mut total = 0usize;
                for (i, &x) in e.iter().enumerate() {
                    t.exps[j][i] = x;
                    total += x as usize;
                }
                if total > degree {
                    r.pos -= n_params;
                    return Err(r.err("terms.exps", FileProblem::BadNumber(total as f64)));
                }
            }
            t
        }
        1 => {
            let width = r.f64("terms.width")?;
            if !(width > 0.0) || n_terms < 1 + n_params {
                return Err(r.err("terms.width", FileProblem::BadNumber(width)));
            }
            let mut centers = [[0.0; MAX_PARAMS]; MAX_TERMS];
            for c in centers.iter_mut().take(n_terms - 1 - n_params) {
                r.f64s(&mut c[..n_params], "terms.centers")?;
            }
            Terms::gaussian(n_params, &centers[..n_terms - 1 - n_params], width)
                .ok_or(r.err("terms", FileProblem::BadNumber(width)))?
        }
        c => return Err(r.err("terms.kind", FileProblem::BadCode(c))),
    };
    g.terms = terms;
    for k in 0..g.rank {
        r.f64s(&mut g.coef[k][..n_terms], "group.coef")?;
    }
    Ok(g)
}
