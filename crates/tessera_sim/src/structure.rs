//! Structural edits: rules ask, the Structure stage applies.
//!
//! A rule never spawns or despawns an entity itself. It pushes an [`Edit`] into
//! the [`Edits`] resource, naming the particle on whose behalf it asks (the
//! requester). The Structure stage applies all edits of the step sorted by
//! requester id (edits of one requester keep their order), so the result does
//! not depend on the order in which a rule happened to visit particles. New
//! particles take ids from [`NextParticleId`] in that order: the same scene and
//! seed always give the same ids.

use std::collections::HashMap;

use bevy_ecs::{
    entity::Entity,
    resource::Resource,
    world::{EntityWorldMut, World},
};
use tessera_core::{
    CellMember, ContactForce, Force, Kind, KindId, Particle, ParticleId, Position, Radius, Real, Vector, Velocity,
};
use tessera_mechanics::PairLaw;

use crate::{
    builder::ParticleSpec,
    resources::{Model, Packed, Settings},
};

/// One structural edit.
#[derive(Clone, Debug, PartialEq)]
pub enum Edit<const D: usize> {
    /// A new particle (for example a daughter after a division).
    Spawn(ParticleSpec<D>),
    /// Remove a particle.
    Despawn(ParticleId),
    /// Change a particle's kind (its pair parameters follow the new kind).
    SetKind(ParticleId, KindId),
    /// Change a particle's radius, m.
    SetRadius(ParticleId, Real),
}

/// The edits asked for during the current step.
///
/// ```
/// use tessera_core::{KindRegistry, ParticleId, Vector};
/// use tessera_sim::{Edits, ParticleSpec, SimBuilder};
/// let c = KindRegistry::paper().id("C").unwrap();
/// let mut b = SimBuilder::<2>::new().threads(1);
/// b.add_particle(ParticleSpec::new(c, Vector::<2>::zeros()));
/// let mut sim = b.build().unwrap();
/// // between steps, a program asks like a rule does
/// sim.world_mut().resource_mut::<Edits<2>>().spawn(ParticleId(0), ParticleSpec::new(c, Vector::<2>::new(0.45e-6, 0.0)));
/// sim.step().unwrap();
/// assert_eq!(sim.particles().len(), 2);
/// assert_eq!(sim.particles()[1].id, ParticleId(1));
/// ```
#[derive(Resource, Debug)]
pub struct Edits<const D: usize> {
    pending: Vec<(ParticleId, Edit<D>)>,
}

impl<const D: usize> Default for Edits<D> {
    fn default() -> Self {
        Self { pending: Vec::new() }
    }
}

impl<const D: usize> Edits<D> {
    /// Asks for `edit` on behalf of particle `requester`.
    pub fn push(&mut self, requester: ParticleId, edit: Edit<D>) {
        self.pending.push((requester, edit));
    }

    /// Asks for a new particle.
    pub fn spawn(&mut self, requester: ParticleId, particle: ParticleSpec<D>) {
        self.push(requester, Edit::Spawn(particle));
    }

    /// Asks for `id` to be removed.
    pub fn despawn(&mut self, id: ParticleId) {
        self.push(id, Edit::Despawn(id));
    }

    /// Asks for `id` to change kind.
    pub fn set_kind(&mut self, id: ParticleId, kind: KindId) {
        self.push(id, Edit::SetKind(id, kind));
    }

    /// Asks for `id` to change radius (m).
    pub fn set_radius(&mut self, id: ParticleId, radius: Real) {
        self.push(id, Edit::SetRadius(id, radius));
    }

    /// Edits waiting for the next Structure stage.
    pub fn len(&self) -> usize {
        self.pending.len()
    }

    /// Whether nothing waits.
    pub fn is_empty(&self) -> bool {
        self.pending.is_empty()
    }
}

/// The id the next spawned particle gets.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Eq)]
pub struct NextParticleId(pub u64);

/// Spawns a particle entity: identity, kind, mechanics, and the cell
/// membership and contact-force tracking when they apply.
pub(crate) fn spawn_particle<'w, const D: usize>(
    world: &'w mut World,
    id: ParticleId,
    spec: &ParticleSpec<D>,
    radius: Real,
    track_contact: bool,
) -> EntityWorldMut<'w> {
    let mut e = world.spawn((
        Particle(id),
        Kind(spec.kind),
        Position(spec.position),
        Velocity(spec.velocity),
        Radius(radius),
        Force(Vector::<D>::zeros()),
    ));
    if let Some(cell) = spec.cell {
        e.insert(CellMember(cell));
    }
    if track_contact {
        e.insert(ContactForce(0.0));
    }
    e
}

/// Applies the step's edits in requester order. Invalid edits (an unknown
/// kind, a radius that is not positive, an id that does not exist) are skipped
/// with a warning: they are a rule's bug, and skipping keeps the run valid.
pub(crate) fn apply_edits<L: PairLaw, const D: usize>(world: &mut World) {
    if world.resource::<Edits<D>>().pending.is_empty() {
        return;
    }
    let mut pending = std::mem::take(&mut world.resource_mut::<Edits<D>>().pending);
    pending.sort_by_key(|(requester, _)| *requester);
    let index: HashMap<ParticleId, Entity> =
        world.query::<(Entity, &Particle)>().iter(world).map(|(e, p)| (p.0, e)).collect();
    let track_contact = world.resource::<Settings>().track_contact;
    let mut changed = false;
    for (requester, edit) in pending {
        match edit {
            Edit::Spawn(p) => {
                let Some(kind) = world.resource::<Model<L>>().kinds.try_get(p.kind) else {
                    tracing::warn!(?requester, kind = p.kind.0, "spawn of an unknown kind skipped");
                    continue;
                };
                let (radius, drag) = (p.radius.unwrap_or(kind.radius), kind.drag > 0.0);
                let finite = p.position.iter().chain(p.velocity.iter()).all(|c| c.is_finite());
                if !(radius.is_finite() && radius > 0.0 && finite) {
                    tracing::warn!(?requester, radius, "spawn with a non-finite state or radius skipped");
                    continue;
                }
                // a kind new to the scene may bring the drag pass with it
                world.resource_mut::<Model<L>>().drag |= drag;
                let id = {
                    let mut next = world.resource_mut::<NextParticleId>();
                    next.0 += 1;
                    ParticleId(next.0 - 1)
                };
                spawn_particle(world, id, &p, radius, track_contact);
                changed = true;
            }
            Edit::Despawn(id) => match index.get(&id) {
                Some(&e) if world.despawn(e) => changed = true,
                _ => tracing::warn!(?id, "despawn of an unknown particle skipped"),
            },
            Edit::SetKind(id, kind) => {
                let drag = world.resource::<Model<L>>().kinds.try_get(kind).map(|k| k.drag > 0.0);
                match (index.get(&id).and_then(|&e| world.get_mut::<Kind>(e)), drag) {
                    (Some(mut k), Some(drag)) => {
                        k.0 = kind;
                        world.resource_mut::<Model<L>>().drag |= drag;
                    }
                    _ => tracing::warn!(?id, kind = kind.0, "kind change skipped (unknown particle or kind)"),
                }
            }
            Edit::SetRadius(id, radius) => match index.get(&id).and_then(|&e| world.get_mut::<Radius>(e)) {
                Some(mut r) if radius.is_finite() && radius > 0.0 => r.0 = radius,
                _ => tracing::warn!(?id, radius, "radius change skipped (unknown particle or radius)"),
            },
        }
    }
    if changed {
        world.resource_mut::<Packed<D>>().layout_dirty = true;
    }
}
