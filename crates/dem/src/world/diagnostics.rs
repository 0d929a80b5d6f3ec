//! What a world can tell about itself without advancing: every contact through one visitor
//! (`World::visit`), and on it the health check, the energies and the contact list.

use super::World;
use crate::contact::geometry;
use crate::contact::law::Touch;
use crate::contact::{ContactForce, ContactLaw};
use crate::pipeline::forces::{BodyNow, body_touch, contact, wall_touch};
use crate::state::body::Body;
use glam::DVec3;

/// Why a world is no longer a trustworthy simulation: found by `World::health`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Divergence {
    pub step: u64,
    pub time: f64,
    /// The grain's stable id, or None for the body.
    pub id: Option<u32>,
    pub position: DVec3,
    pub cause: String,
}

impl std::fmt::Display for Divergence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let who = self
            .id
            .map_or("the body".to_string(), |i| format!("grain {i}"));
        write!(
            f,
            "step {}, t = {:.6e} s: {who} at ({:.4e}, {:.4e}, {:.4e}) m: {}",
            self.step, self.time, self.position.x, self.position.y, self.position.z, self.cause
        )
    }
}

/// The other side of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Partner {
    Grain(u32),
    Wall(u32),
    Body,
}

/// One contact in touch (see `World::contacts`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Contact {
    /// The grain's id; None for the body (in a body-wall contact).
    pub a: Option<u32>,
    pub b: Partner,
    /// Middle of the overlap (m).
    pub point: DVec3,
    /// Unit normal from a to b.
    pub normal: DVec3,
    /// |F_n| (N).
    pub normal_force: f64,
    /// Tangential force on a (N).
    pub tangential_force: DVec3,
    /// Overlap (m).
    pub overlap: f64,
    /// The triangle of the mesh it lies on (a contact with a mesh wall or a mesh body).
    #[serde(default)]
    pub triangle: Option<u32>,
}

/// The other side of a contact seen by the visitor (grains by index).
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Other {
    Grain(usize),
    Wall(usize),
    Body,
}

/// One overlapping contact as `World::visit` shows it.
pub(crate) struct Seen<'a> {
    /// The grain's index; None for the body (in a body-wall contact).
    pub a: Option<usize>,
    pub b: Other,
    /// A's centre and radius.
    pub centre: DVec3,
    pub radius: f64,
    pub touch: Touch<f64>,
    pub law: &'a ContactLaw,
    /// The springs as stored (zero where the contact was not in touch at the last
    /// evaluation: their stored values are stale then).
    pub tangential: DVec3,
    pub rolling: DVec3,
    /// Pair k's force of the last evaluation, where recorded.
    pub recorded: Option<(DVec3, DVec3)>,
    /// The mesh's triangle it lies on (a mesh's contact; for an edge or vertex, the lowest
    /// triangle that has it).
    pub tri: Option<u32>,
}

impl Seen<'_> {
    /// Overlap (m).
    pub fn delta(&self) -> f64 {
        self.touch.delta
    }

    pub fn normal(&self) -> DVec3 {
        self.touch.n.into()
    }

    /// The force of the last evaluation: recorded, or evaluated again from the state (its
    /// springs as stored, no new slip; the damping then uses the velocities after the final
    /// half kick, a difference of order dt in the damping term only).
    pub fn force(&self) -> ContactForce {
        if let Some((force, lever)) = self.recorded {
            return ContactForce {
                force,
                lever,
                roll: DVec3::ZERO,
                normal: (-force.dot(self.normal())).max(0.0),
            };
        }
        let (mut h, mut r) = (self.tangential, self.rolling);
        contact(self.law, &self.touch, &mut h, Some(&mut r), 0.0, None)
    }
}

impl World {
    fn body_now(b: &Body) -> BodyNow {
        BodyNow {
            pos: b.pos,
            vel: b.vel,
            omega: b.omega,
            radius: b.radius,
            mass: b.mass,
        }
    }

    /// Every overlapping contact of the state, in order: the listed grain pairs, each grain's
    /// walls, the grains touching the body, the body's walls. The one place diagnostics find
    /// contacts (the force pass finds them per block, in `pipeline`).
    pub(crate) fn visit(&self, mut f: impl FnMut(&Seen)) {
        let p = &self.state.particles;
        let stride = self.stride();
        let spring = |v: &[DVec3], k: usize| v.get(k).copied().unwrap_or(DVec3::ZERO);
        let pl = &self.state.pairs;
        let recorded = self.work.out.len() == pl.len();
        for k in 0..pl.len() {
            let (a, b, touching, hist, roll) = pl.pair(k);
            let (ra, rb) = (p.radius[a], p.radius[b]);
            let Some((delta, n)) = geometry::sphere_pair(p.pos[a], ra, p.pos[b], rb) else {
                continue;
            };
            let v_rel = p.vel[a] - p.vel[b] + (ra * p.omega[a] + rb * p.omega[b]).cross(n);
            let current = |v: DVec3| if touching { v } else { DVec3::ZERO };
            f(&Seen {
                a: Some(a),
                b: Other::Grain(b),
                centre: p.pos[a],
                radius: ra,
                touch: Touch {
                    delta,
                    n: n.into(),
                    sqrt_r_star: pl.sqrt_r_star(k),
                    v_rel: v_rel.into(),
                    w_rel: (p.omega[a] - p.omega[b]).into(),
                    m_star: p.mass[a] * p.mass[b] / (p.mass[a] + p.mass[b]),
                },
                law: &self.derived.laws.grain,
                tangential: current(hist),
                rolling: current(roll),
                recorded: (recorded && touching).then(|| {
                    let o = self.work.out[k];
                    (o.force, o.lever)
                }),
                tri: None,
            });
        }
        for k in 0..p.len() {
            for (wi, wall) in self.state.walls.iter().enumerate() {
                if let Some((delta, n)) = wall.shape.touch(p.pos[k], p.radius[k]) {
                    let s = k * stride + wi;
                    f(&Seen {
                        a: Some(k),
                        b: Other::Wall(wi),
                        centre: p.pos[k],
                        radius: p.radius[k],
                        touch: wall_touch(delta, n, p.radius[k], p.vel[k], p.omega[k], p.mass[k]),
                        law: &self.derived.laws.wall[wi],
                        tangential: spring(&self.state.wall_hist, s),
                        rolling: spring(&self.state.wall_roll, s),
                        recorded: None,
                        tri: None,
                    });
                }
            }
            for m in 0..self.state.meshes.len() {
                let base = k * stride + self.mesh_slot(m);
                let (c, r) = (p.pos[k], p.radius[k]);
                // The body's surface moves with the body; its contacts are the body's.
                let body = (self.state.body.as_ref()).filter(|_| self.state.meshes[m].of_body);
                self.visit_mesh(
                    m,
                    Some(k),
                    (c, r),
                    base,
                    &self.state.wall_key,
                    &mut |t, s| {
                        let (v_wall, m_star) = match body {
                            None => (self.state.meshes[m].velocity, p.mass[k]),
                            Some(b) => (
                                b.velocity_at(t.point),
                                p.mass[k] * b.mass / (p.mass[k] + b.mass),
                            ),
                        };
                        f(&Seen {
                            a: Some(k),
                            b: match body {
                                None => Other::Wall(self.state.walls.len() + m),
                                Some(_) => Other::Body,
                            },
                            centre: c,
                            radius: r,
                            touch: wall_touch(
                                t.delta,
                                t.n,
                                r,
                                p.vel[k] - v_wall,
                                p.omega[k],
                                m_star,
                            ),
                            law: &self.derived.laws.wall[self.state.walls.len() + m],
                            tangential: spring(&self.state.wall_hist, base + s),
                            rolling: spring(&self.state.wall_roll, base + s),
                            recorded: None,
                            tri: Some(t.tri),
                        })
                    },
                );
            }
        }
        let Some(body) = &self.state.body else {
            return;
        };
        let b = Self::body_now(body);
        let bl = &self.state.body_list;
        for (m, &k) in bl.idx.iter().enumerate() {
            let k = k as usize;
            if let Some(t) = body_touch(p.pos[k], p.vel[k], p.omega[k], p.radius[k], p.mass[k], &b)
            {
                f(&Seen {
                    a: Some(k),
                    b: Other::Body,
                    centre: p.pos[k],
                    radius: p.radius[k],
                    touch: t,
                    law: &self.derived.laws.body_grain,
                    tangential: spring(&bl.hist, m),
                    rolling: spring(&bl.roll, m),
                    recorded: None,
                    tri: None,
                });
            }
        }
        let own = self.body_mesh();
        let walls = self.state.walls.len();
        for (i, (c, r)) in body.wall_spheres().into_iter().enumerate() {
            let run = i * stride;
            let v = if body.shape.is_some() {
                body.velocity_at(c)
            } else {
                b.vel
            };
            for (wi, wall) in self.state.walls.iter().enumerate() {
                if let Some((delta, n)) = wall.shape.touch(c, r) {
                    f(&Seen {
                        a: None,
                        b: Other::Wall(wi),
                        centre: c,
                        radius: r,
                        touch: wall_touch(delta, n, r, v, b.omega, b.mass),
                        law: &self.derived.laws.body_wall[wi],
                        tangential: spring(&bl.wall_hist, run + wi),
                        rolling: spring(&bl.wall_roll, run + wi),
                        recorded: None,
                        tri: None,
                    });
                }
            }
            for m in (0..self.state.meshes.len()).filter(|&m| Some(m) != own) {
                let base = run + self.mesh_slot(m);
                let w = walls + m;
                self.visit_mesh(m, None, (c, r), base, &bl.wall_key, &mut |t, s| {
                    f(&Seen {
                        a: None,
                        b: Other::Wall(w),
                        centre: c,
                        radius: r,
                        touch: wall_touch(
                            t.delta,
                            t.n,
                            r,
                            v - self.state.meshes[m].velocity,
                            b.omega,
                            b.mass,
                        ),
                        law: &self.derived.laws.body_wall[w],
                        tangential: spring(&bl.wall_hist, base + s),
                        rolling: spring(&bl.wall_roll, base + s),
                        recorded: None,
                        tri: Some(t.tri),
                    })
                });
            }
        }
    }

    /// Mesh `m`'s contacts with the sphere (c, r), grain `k` or (None) one of the body's, each with the slot its spring is
    /// in (`keys`, from `base`: as the force pass assigned them).
    fn visit_mesh(
        &self,
        m: usize,
        k: Option<usize>,
        (c, r): (DVec3, f64),
        base: usize,
        keys: &[DVec3],
        f: &mut dyn FnMut(&crate::mesh::MeshTouch, usize),
    ) {
        let mw = &self.state.meshes[m];
        let n = self.state.particles.len();
        let mut found = Vec::new();
        let tris: &[u32] = match (k, self.derived.meshes.get(m)) {
            (Some(k), Some(near)) if near.start.len() == n + 1 => {
                &near.tris[near.start[k] as usize..near.start[k + 1] as usize]
            }
            // (A body's surface is binned in the body's frame: scanned whole here.)
            (_, Some(near)) if !near.bins.is_empty() && !mw.of_body => {
                near.bins.near(&mw.mesh, c, r, &mut found);
                &found
            }
            _ => {
                found.extend(0..mw.mesh.len() as u32);
                &found
            }
        };
        let touches = crate::mesh::contacts::touches(&mw.mesh, tris, c, r, mw.smooth_cos());
        let mut slot_keys = [DVec3::ZERO; crate::mesh::SLOTS];
        for (s, key) in slot_keys.iter_mut().enumerate() {
            *key = keys.get(base + s).copied().unwrap_or(DVec3::ZERO);
        }
        let slots = crate::mesh::contacts::assign(&touches, &slot_keys, mw.match_cos());
        for (t, &s) in touches.as_slice().iter().zip(&slots) {
            f(t, s);
        }
    }

    /// Check the state: every value finite, no grain through a wall, no overlap above
    /// `max_overlap` times the smaller radius. A failure names the grain and the likely cause.
    /// O(grains + listed pairs): call it every few hundred steps, not every step.
    pub fn health(&self, max_overlap: f64) -> Result<(), Divergence> {
        let p = &self.state.particles;
        let dt = self.state.config.dt;
        let hint = format!(
            "likely cause: a time step (dt = {dt:.3e} s) too large for the stiffness, or grains that started overlapping"
        );
        let fail = |k: Option<usize>, pos: DVec3, cause: String| Divergence {
            step: self.state.steps,
            time: self.state.time,
            id: k.map(|k| p.id[k]),
            position: pos,
            cause: format!("{cause}; {hint}"),
        };
        for k in 0..p.len() {
            let (x, r) = (p.pos[k], p.radius[k]);
            if !(x.is_finite() && p.vel[k].is_finite() && p.omega[k].is_finite()) {
                return Err(fail(
                    Some(k),
                    x,
                    "position or velocity is not finite (NaN or inf)".into(),
                ));
            }
            if let Some(w) = self.state.walls.iter().position(|w| w.shape.passed(x, r)) {
                return Err(fail(Some(k), x, format!("passed through wall {w}")));
            }
        }
        if let Some(b) = &self.state.body
            && !(b.pos.is_finite() && b.vel.is_finite() && b.omega.is_finite())
        {
            return Err(fail(
                None,
                b.pos,
                "position or velocity is not finite (NaN or inf)".into(),
            ));
        }
        // The body against the walls, by the grains' rule: through one, or overlapping it by
        // more than `max_overlap` of its radius.
        // (A mesh body by its vertices' spheres.)
        let own = self.body_mesh();
        for (c, r) in self.state.body.iter().flat_map(Body::wall_spheres) {
            for m in (0..self.state.meshes.len()).filter(|&m| Some(m) != own) {
                let w = self.state.walls.len() + m;
                let mut deepest = 0.0f64;
                self.visit_mesh(m, None, (c, r), 0, &[], &mut |t, _| {
                    deepest = deepest.max(t.delta)
                });
                if deepest > max_overlap * r {
                    return Err(fail(
                        None,
                        c,
                        format!(
                            "the body overlaps wall {w} (mesh {:?}) by {:.1} % of its radius",
                            self.state.meshes[m].name,
                            100.0 * deepest / r
                        ),
                    ));
                }
            }
            for (w, wall) in self.state.walls.iter().enumerate() {
                if wall.shape.passed(c, r) {
                    return Err(fail(None, c, format!("the body passed through wall {w}")));
                }
                if let Some((delta, _)) = wall.shape.touch(c, r)
                    && delta > max_overlap * r
                {
                    return Err(fail(
                        None,
                        c,
                        format!(
                            "the body overlaps wall {w} by {:.1} % of its radius",
                            100.0 * delta / r
                        ),
                    ));
                }
            }
        }
        let mut first = None;
        self.visit(|s| {
            if first.is_some() {
                return;
            }
            let (Some(k), delta) = (s.a, s.delta()) else {
                return;
            };
            let (what, r) = match s.b {
                Other::Wall(w) => match w.checked_sub(self.state.walls.len()) {
                    Some(m) => (
                        format!("wall {w} (mesh {:?})", self.state.meshes[m].name),
                        s.radius,
                    ),
                    None => (format!("wall {w}"), s.radius),
                },
                Other::Grain(j) => (format!("grain {}", p.id[j]), s.radius.min(p.radius[j])),
                Other::Body => ("the body".to_string(), s.radius),
            };
            if delta > max_overlap * r {
                let of = match s.b {
                    Other::Grain(_) => "the smaller radius",
                    _ => "its radius",
                };
                first = Some(fail(
                    Some(k),
                    s.centre,
                    format!("overlaps {what} by {:.1} % of {of}", 100.0 * delta / r),
                ));
            }
        });
        first.map_or(Ok(()), Err)
    }

    /// Kinetic energy of the grains and the body (J).
    pub fn kinetic_energy(&self) -> f64 {
        self.state.particles.kinetic_energy()
            + self.state.body.as_ref().map_or(0.0, Body::kinetic_energy)
    }

    /// Gravitational potential energy -m g . x of the grains and the body (J).
    pub fn potential_energy(&self) -> f64 {
        let g = self.state.config.gravity;
        let p = &self.state.particles;
        let grains: f64 = (0..p.len()).map(|k| -p.mass[k] * g.dot(p.pos[k])).sum();
        grains
            + self
                .state
                .body
                .as_ref()
                .map_or(0.0, |b| -b.mass * g.dot(b.pos))
    }

    /// Elastic energy stored in all contacts (J), from the current positions and springs.
    pub fn elastic_energy(&self) -> f64 {
        let mut e = 0.0;
        self.visit(|s| {
            e += s
                .law
                .energy(s.touch.sqrt_r_star, s.delta(), s.tangential, s.rolling);
        });
        e
    }

    /// Every grain-grain contact now in touch: (id_a, id_b, force on a), as of the last
    /// evaluation (see `set_record_pair_forces`).
    pub fn pair_contacts(&self) -> Vec<(u32, u32, ContactForce)> {
        let id = &self.state.particles.id;
        let mut out = Vec::new();
        self.visit(|s| {
            if let (Some(a), Other::Grain(b)) = (s.a, s.b) {
                out.push((id[a], id[b], s.force()));
            }
        });
        out
    }

    /// Every contact in touch: grain-grain (the forces of the last evaluation, exactly, when
    /// recorded: `set_record_pair_forces`), grain-wall, grain-body and body-wall. The others
    /// are evaluated again from the state (their springs as stored, no new slip), so their
    /// damping uses the velocities after the step's final half kick rather than the mid-step
    /// ones: a difference of order dt in the damping term only.
    pub fn contacts(&self) -> Vec<Contact> {
        let id = &self.state.particles.id;
        let mut out = Vec::new();
        self.visit(|s| {
            let n = s.normal();
            let f = s.force().force;
            let fn_ = f.dot(n);
            out.push(Contact {
                a: s.a.map(|k| id[k]),
                b: match s.b {
                    Other::Grain(j) => Partner::Grain(id[j]),
                    Other::Wall(w) => Partner::Wall(w as u32),
                    Other::Body => Partner::Body,
                },
                point: s.centre + (s.radius - 0.5 * s.delta()) * n,
                normal: n,
                normal_force: (-fn_).max(0.0),
                tangential_force: f - fn_ * n,
                overlap: s.delta(),
                triangle: s.tri,
            });
        });
        out
    }
}
