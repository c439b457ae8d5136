//! Placing particles: resolved templates, lattice and random insertion
//! without overlaps, and reading a LAMMPS data file.
//!
//! Owns: turning a template into a free sphere or a clump in the world at a
//! given place, the overlap test of a candidate against what is already
//! there (spheres and walls), and the insertion methods. Must not: parse
//! scene TOML (the builder hands it resolved values).

use crate::bodies::{BodyInit, clump_mass_properties};
use crate::particles::{MaterialId, SphereInit};
use crate::rng::Pcg32;
use crate::world::World;
use crate::{Quat, Vec3};
use std::collections::HashMap;

/// A particle template ready to instantiate.
#[derive(Clone, Debug)]
pub struct Template {
    pub name: String,
    pub material: MaterialId,
    pub density: f64,
    pub kind: TemplateKind,
}

#[derive(Clone, Debug)]
pub enum TemplateKind {
    /// Sphere with diameter uniform in [d_min, d_max] [m].
    Sphere { d_min: f64, d_max: f64 },
    /// Rigid clump; members (radius, offset) in its principal frame.
    Clump {
        members: Vec<(f64, Vec3)>,
        mass: f64,
        inertia: Vec3,
    },
}

impl Template {
    /// Builds a clump template from member centres and radii in any frame:
    /// the members are moved to the principal frame about the centre of mass.
    pub fn clump(
        name: &str,
        material: MaterialId,
        density: f64,
        centres: &[Vec3],
        radii: &[f64],
    ) -> Self {
        let (mass, com, inertia, rot) = clump_mass_properties(centres, radii, density, 64);
        let members = centres
            .iter()
            .zip(radii)
            .map(|(c, &r)| (r, rot.inverse_transform_vector(&(c - com))))
            .collect();
        Template {
            name: name.into(),
            material,
            density,
            kind: TemplateKind::Clump {
                members,
                mass,
                inertia,
            },
        }
    }

    /// Radius of the sphere that encloses every instance [m].
    pub fn bounding_radius(&self) -> f64 {
        match &self.kind {
            TemplateKind::Sphere { d_max, .. } => 0.5 * d_max,
            TemplateKind::Clump { members, .. } => members
                .iter()
                .map(|(r, o)| r + o.norm())
                .fold(0.0, f64::max),
        }
    }

    /// Largest member sphere radius [m].
    pub fn max_sphere_radius(&self) -> f64 {
        match &self.kind {
            TemplateKind::Sphere { d_max, .. } => 0.5 * d_max,
            TemplateKind::Clump { members, .. } => members.iter().map(|m| m.0).fold(0.0, f64::max),
        }
    }

    /// Smallest member sphere radius [m].
    pub fn min_sphere_radius(&self) -> f64 {
        match &self.kind {
            TemplateKind::Sphere { d_min, .. } => 0.5 * d_min,
            TemplateKind::Clump { members, .. } => {
                members.iter().map(|m| m.0).fold(f64::INFINITY, f64::min)
            }
        }
    }

    /// Spheres one instance adds.
    pub fn spheres_per_particle(&self) -> usize {
        match &self.kind {
            TemplateKind::Sphere { .. } => 1,
            TemplateKind::Clump { members, .. } => members.len(),
        }
    }

    /// Mass of the heaviest instance [kg].
    pub fn max_mass(&self) -> f64 {
        match &self.kind {
            TemplateKind::Sphere { d_max, .. } => {
                self.density * std::f64::consts::PI / 6.0 * d_max.powi(3)
            }
            TemplateKind::Clump { mass, .. } => *mass,
        }
    }

    /// Mean volume of an instance [m^3] (solid volume, overlaps counted once).
    pub fn mean_volume(&self) -> f64 {
        match &self.kind {
            TemplateKind::Sphere { d_min, d_max } => {
                // E[d^3] for d uniform in [a, b] = (b^4 - a^4) / (4 (b - a)).
                let e3 = if d_max > d_min {
                    (d_max.powi(4) - d_min.powi(4)) / (4.0 * (d_max - d_min))
                } else {
                    d_min.powi(3)
                };
                std::f64::consts::PI / 6.0 * e3
            }
            TemplateKind::Clump { mass, .. } => mass / self.density,
        }
    }

    /// Puts one instance at `pos` with orientation `quat` and velocity `vel`;
    /// `diameter` is used by spheres. Returns the dense index of its first sphere.
    pub fn place(
        &self,
        world: &mut World,
        pos: Vec3,
        quat: Quat,
        vel: Vec3,
        diameter: f64,
        tag: u32,
    ) -> usize {
        match &self.kind {
            TemplateKind::Sphere { .. } => {
                let r = 0.5 * diameter;
                world.add_sphere(SphereInit {
                    pos,
                    vel,
                    omega: Vec3::zeros(),
                    radius: r,
                    mass: self.density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r,
                    material: self.material,
                    body: crate::particles::NO_BODY,
                    tag,
                })
            }
            TemplateKind::Clump {
                members,
                mass,
                inertia,
            } => {
                let first = world.particles.owned();
                let b = BodyInit {
                    pos,
                    vel,
                    quat,
                    omega: Vec3::zeros(),
                    mass: *mass,
                    inertia: *inertia,
                    template: 0,
                };
                world.add_body(&b, members, self.material, tag);
                first
            }
        }
    }

    /// Draws a diameter from the template's distribution [m].
    pub fn draw_diameter(&self, rng: &mut Pcg32) -> f64 {
        match &self.kind {
            TemplateKind::Sphere { d_min, d_max } if d_max > d_min => rng.range(*d_min, *d_max),
            TemplateKind::Sphere { d_min, .. } => *d_min,
            TemplateKind::Clump { .. } => 0.0,
        }
    }
}

/// Spatial hash of bounding spheres already placed, for overlap tests.
pub struct Occupancy {
    cell: f64,
    map: HashMap<(i64, i64, i64), Vec<(Vec3, f64)>>,
    /// Every sphere is also entered at these shifts (its periodic images).
    images: Vec<Vec3>,
}

impl Occupancy {
    /// Occupancy of the world's current spheres, hashed in cells of `cell` [m].
    pub fn of_world(world: &World, cell: f64) -> Self {
        Self::of_world_with_images(world, cell, &[])
    }

    /// As `of_world`, with every sphere, present and added, also entered at
    /// each of `images` (the shifts to its periodic images), so that a new
    /// sphere cannot overlap one across a periodic face.
    pub fn of_world_with_images(world: &World, cell: f64, images: &[Vec3]) -> Self {
        let mut o = Occupancy {
            cell,
            map: HashMap::new(),
            images: images.to_vec(),
        };
        let p = &world.particles;
        for i in 0..p.owned() {
            o.add(p.pos[i], p.radius[i]);
        }
        o
    }

    fn key(&self, p: &Vec3) -> (i64, i64, i64) {
        (
            (p.x / self.cell).floor() as i64,
            (p.y / self.cell).floor() as i64,
            (p.z / self.cell).floor() as i64,
        )
    }

    pub fn add(&mut self, c: Vec3, r: f64) {
        let k = self.key(&c);
        self.map.entry(k).or_default().push((c, r));
        for i in 0..self.images.len() {
            let q = c + self.images[i];
            let k = self.key(&q);
            self.map.entry(k).or_default().push((q, r));
        }
    }

    /// Whether a sphere at `c` of radius `r` (no larger than the cell) is clear.
    pub fn is_free(&self, c: &Vec3, r: f64) -> bool {
        let (kx, ky, kz) = self.key(c);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = self.map.get(&(kx + dx, ky + dy, kz + dz)) {
                        for (q, rq) in list {
                            let reach = r + rq;
                            if (q - c).norm_squared() < reach * reach {
                                return false;
                            }
                        }
                    }
                }
            }
        }
        true
    }
}

/// Whether a bounding sphere at `c` of radius `r` touches any wall or has its
/// centre outside the furnace.
pub fn touches_wall(world: &World, c: &Vec3, r: f64) -> bool {
    !world.walls.inside(c)
        || (0..world.walls.prims.len()).any(|p| world.walls.contact(p, c, r).is_some())
}

/// Outcome of an insertion: how many were placed of how many asked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Inserted {
    pub placed: usize,
    pub requested: usize,
}

/// Fills the box [lo, hi] with up to `count` instances on a cubic lattice of
/// spacing slightly above the bounding diameter, bottom layer first, with a
/// small random jitter and random orientation; positions touching a wall or
/// an existing sphere are skipped; with `images` (the shifts to the
/// periodic images), so are positions touching an image of one.
#[allow(clippy::too_many_arguments)]
pub fn insert_lattice(
    world: &mut World,
    t: &Template,
    count: usize,
    lo: Vec3,
    hi: Vec3,
    vel: Vec3,
    tag: u32,
    rng: &mut Pcg32,
    images: &[Vec3],
) -> Inserted {
    let rb = t.bounding_radius();
    let a = 2.0 * rb * 1.05;
    let jitter = 0.02 * rb;
    let n = [
        ((hi.x - lo.x - 2.0 * rb) / a).floor() as i64 + 1,
        ((hi.y - lo.y - 2.0 * rb) / a).floor() as i64 + 1,
        ((hi.z - lo.z - 2.0 * rb) / a).floor() as i64 + 1,
    ];
    let mut occ = Occupancy::of_world_with_images(world, 2.0 * rb.max(world.max_radius), images);
    let mut placed = 0;
    'outer: for iz in 0..n[2].max(0) {
        for iy in 0..n[1].max(0) {
            for ix in 0..n[0].max(0) {
                if placed == count {
                    break 'outer;
                }
                let c = lo
                    + Vec3::new(rb + ix as f64 * a, rb + iy as f64 * a, rb + iz as f64 * a)
                    + Vec3::new(
                        rng.range(-jitter, jitter),
                        rng.range(-jitter, jitter),
                        rng.range(-jitter, jitter),
                    );
                if touches_wall(world, &c, rb) || !occ.is_free(&c, rb) {
                    continue;
                }
                let d = t.draw_diameter(rng);
                let q = if matches!(t.kind, TemplateKind::Clump { .. }) {
                    rng.rotation()
                } else {
                    Quat::identity()
                };
                t.place(world, c, q, vel, d, tag);
                occ.add(c, rb);
                placed += 1;
            }
        }
    }
    Inserted {
        placed,
        requested: count,
    }
}

/// Random sequential addition of up to `count` instances in [lo, hi]
/// without overlaps (bounding spheres); gives up after 2000 misses in a row.
#[allow(clippy::too_many_arguments)]
pub fn insert_random(
    world: &mut World,
    t: &Template,
    count: usize,
    lo: Vec3,
    hi: Vec3,
    vel: Vec3,
    tag: u32,
    rng: &mut Pcg32,
) -> Inserted {
    let rb = t.bounding_radius();
    let mut occ = Occupancy::of_world(world, 2.0 * rb.max(world.max_radius));
    let mut placed = 0;
    let attempts_per = 200;
    let mut misses = 0;
    while placed < count && misses < attempts_per * 10 {
        let c = Vec3::new(
            rng.range(lo.x + rb, hi.x - rb),
            rng.range(lo.y + rb, hi.y - rb),
            rng.range(lo.z + rb, hi.z - rb),
        );
        if touches_wall(world, &c, rb) || !occ.is_free(&c, rb) {
            misses += 1;
            continue;
        }
        misses = 0;
        let d = t.draw_diameter(rng);
        let q = if matches!(t.kind, TemplateKind::Clump { .. }) {
            rng.rotation()
        } else {
            Quat::identity()
        };
        t.place(world, c, q, vel, d, tag);
        occ.add(c, rb);
        placed += 1;
    }
    Inserted {
        placed,
        requested: count,
    }
}

/// One sphere read from a LAMMPS data file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DataAtom {
    pub id: u64,
    pub atom_type: usize,
    pub diameter: f64,
    pub density: f64,
    pub pos: Vec3,
}

/// How many atoms a LAMMPS data file places, for the memory estimate made
/// before anything is read into memory: the header's `N atoms`, else the
/// lines of its `Atoms` section, counted as they stream past. `None` when
/// the file cannot be read (inserting it reports that).
pub fn lammps_data_atom_count(path: &std::path::Path) -> Option<u64> {
    use std::io::BufRead;
    let file = std::io::BufReader::new(std::fs::File::open(path).ok()?);
    let mut in_atoms = false;
    let mut lines = 0u64;
    for line in file.lines() {
        let line = line.ok()?;
        let body = line.split('#').next().unwrap_or("").trim();
        if body.is_empty() {
            continue;
        }
        if !in_atoms && body.ends_with("atoms") {
            if let Some(n) = body.split_whitespace().next().and_then(|w| w.parse().ok()) {
                return Some(n);
            }
        } else if body.starts_with("Atoms") {
            in_atoms = true;
        } else if in_atoms {
            if body.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) {
                break;
            }
            lines += 1;
        }
    }
    Some(lines)
}

/// Reads the `Atoms` section of a LAMMPS data file of atom style sphere
/// (`id type diameter density x y z`). Errors name the line.
pub fn read_lammps_data(text: &str) -> Result<Vec<DataAtom>, String> {
    let mut atoms = Vec::new();
    let mut in_atoms = false;
    let mut expected = None;
    for (ln, line) in text.lines().enumerate() {
        let body = line.split('#').next().unwrap_or("").trim();
        if body.is_empty() {
            continue;
        }
        if body.ends_with("atoms") && expected.is_none() {
            expected = body
                .split_whitespace()
                .next()
                .and_then(|w| w.parse::<usize>().ok());
            continue;
        }
        if body.starts_with("Atoms") {
            in_atoms = true;
            continue;
        }
        if in_atoms {
            if body.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) {
                break; // next section
            }
            let w: Vec<&str> = body.split_whitespace().collect();
            if w.len() < 7 {
                return Err(format!(
                    "line {}: an atom line needs 'id type diameter density x y z'",
                    ln + 1
                ));
            }
            let num = |k: usize| {
                w[k].parse::<f64>().map_err(|_| {
                    format!(
                        "line {}: column {} '{}' is not a number",
                        ln + 1,
                        k + 1,
                        w[k]
                    )
                })
            };
            atoms.push(DataAtom {
                id: num(0)? as u64,
                atom_type: num(1)? as usize,
                diameter: num(2)?,
                density: num(3)?,
                pos: Vec3::new(num(4)?, num(5)?, num(6)?),
            });
        }
    }
    if let Some(n) = expected
        && n != atoms.len()
    {
        return Err(format!(
            "the header declares {n} atoms but the Atoms section has {}",
            atoms.len()
        ));
    }
    if atoms.is_empty() {
        return Err("no 'Atoms' section with atoms found".into());
    }
    Ok(atoms)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sphere just inside the top of a periodic depth blocks a new one
    /// just inside the bottom once its image is entered, as the engine's
    /// ghosts would make them overlap; without images the overlap is missed.
    #[test]
    fn an_image_across_a_periodic_face_blocks_an_overlapping_insertion() {
        let (l, r) = (0.14, 0.0385);
        let shifts = [Vec3::new(0.0, -l, 0.0), Vec3::new(0.0, l, 0.0)];
        let old = Vec3::new(0.5, l - 0.005, 1.0);
        let new = Vec3::new(0.5, 0.03, 1.0);
        // Through the face they are 0.035 m apart, under 2r = 0.077 m.
        let mut plain = Occupancy {
            cell: 2.0 * r,
            map: HashMap::new(),
            images: Vec::new(),
        };
        plain.add(old, r);
        assert!(
            plain.is_free(&new, r),
            "without images the overlap is missed"
        );
        let mut with = Occupancy {
            images: shifts.to_vec(),
            ..plain
        };
        with.map.clear();
        with.add(old, r);
        assert!(!with.is_free(&new, r));
        // Beside it, farther than 2r from the sphere and its images: free.
        assert!(with.is_free(&Vec3::new(0.58, 0.03, 1.0), r));
    }
}
