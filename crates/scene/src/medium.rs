//! Nested dielectrics by interface priorities (Schmidt and Budge, "Simple Nested Dielectrics in
//! Ray Traced Images", JGT 2002).
//!
//! A path keeps the stack of dielectric solids it is inside. Where two solids overlap, the one
//! of higher `priority` (glTF material `extras`: `"priority": <integer>`, default 0) is the
//! medium present there; a surface of a solid that is not the highest-priority one in the place
//! it bounds is a false interface, crossed without refraction. A liquid in a glass is modelled
//! with the liquid's surface slightly overlapping the glass wall and the glass given the higher
//! priority (e.g. glass 2, cognac 1): a ray leaving the glass wall into the liquid then refracts
//! once, with eta = 1.5 / 1.36, and the liquid's own surface inside the wall is skipped.
//! With equal priorities (the default) the most recently entered solid wins, which is a plain
//! stack of nested media; where two such solids overlap, the surface of the one entered first
//! is a false interface while the path is inside the other.

use std::mem::MaybeUninit;

use glam::Vec3;

/// One medium a path is inside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Medium {
    /// Index of its material in `Scene::materials`.
    pub material: u32,
    pub ior: f32,
    /// Beer's law sigma_a per metre.
    pub absorption: Vec3,
    pub priority: i32,
}

/// The index of refraction outside every solid.
pub const AIR_IOR: f32 = 1.0;

/// How many nested solids a path can be inside at once; deeper entries are ignored (the
/// medium reported stays the outer one), which only matters for pathological scenes.
pub const MAX_DEPTH: usize = 8;

/// What a path meets at a dielectric surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Interface {
    /// The surface lies inside a medium of higher priority: continue straight on, after
    /// [`MediumStack::enter`] or [`MediumStack::exit`] to record the crossing.
    False,
    /// A real boundary between media of indices `eta_i` (the side the path comes from) and
    /// `eta_t`.
    True { eta_i: f32, eta_t: f32 },
}

/// What crossing a solid's surface does to the media a path is in: a few bytes where the
/// whole stack is 200 (the photon tracer updates its one stack in place).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Crossing {
    /// Into the solid of this medium.
    Enter(Medium),
    /// Out of the solid of this material.
    Exit(u32),
}

/// The media a path is in (fixed capacity, no allocation), starting in air.
#[derive(Clone, Copy)]
pub struct MediumStack {
    /// The first `len` are written; the rest are never read. Left uninitialised: every photon
    /// starts a stack, and filling the other slots cost 18 instructions a photon on `ring`
    /// and 91 on `sphere`, whose photons copy stacks at each dielectric.
    media: [MaybeUninit<Medium>; MAX_DEPTH],
    len: usize,
}

impl std::fmt::Debug for MediumStack {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.media()).finish()
    }
}

impl Default for MediumStack {
    fn default() -> Self {
        Self::new()
    }
}

impl MediumStack {
    /// A path in air.
    pub fn new() -> Self {
        MediumStack {
            media: [const { MaybeUninit::uninit() }; MAX_DEPTH],
            len: 0,
        }
    }

    /// The media entered, outermost first.
    pub fn media(&self) -> &[Medium] {
        // SAFETY: the first `len` (at most MAX_DEPTH) slots are written (`enter`, and `exit`
        // moves written slots down), and MaybeUninit<Medium> has Medium's layout.
        unsafe { std::slice::from_raw_parts(self.media.as_ptr().cast::<Medium>(), self.len) }
    }

    /// The medium present where the path is: the highest priority, the latest entered among
    /// equals; None in air.
    pub fn current(&self) -> Option<&Medium> {
        Self::winner(self.media(), None)
    }

    fn winner(media: &[Medium], skip: Option<u32>) -> Option<&Medium> {
        let mut best: Option<&Medium> = None;
        for m in media.iter().filter(|m| Some(m.material) != skip) {
            if best.is_none_or(|b| m.priority >= b.priority) {
                best = Some(m);
            }
        }
        best
    }

    /// Whether the path is inside a solid of this material.
    pub fn contains(&self, material: u32) -> bool {
        self.media().iter().any(|m| m.material == material)
    }

    /// Classifies a hit on the surface of `medium`'s solid: `entering` when the path crosses
    /// from outside (direction against the outward geometric normal).
    pub fn interface(&self, medium: &Medium, entering: bool) -> Interface {
        let current = self.current();
        if entering {
            if current.is_some_and(|c| c.priority > medium.priority) {
                return Interface::False;
            }
            let eta_i = current.map_or(AIR_IOR, |c| c.ior);
            Interface::True {
                eta_i,
                eta_t: medium.ior,
            }
        } else {
            let false_interface = if self.contains(medium.material) {
                // The surface is real only where this solid is the medium present: otherwise
                // the current medium (of higher priority, or of equal priority entered later)
                // is there on both sides.
                current.is_some_and(|c| c.material != medium.material)
            } else {
                // Leaving a solid the path is not recorded in (a stray hit, or one lost to the
                // capacity) is treated as a real boundary to what remains, unless a medium of
                // higher priority is present.
                current.is_some_and(|c| c.priority > medium.priority)
            };
            if false_interface {
                return Interface::False;
            }
            let rest = Self::winner(self.media(), Some(medium.material));
            Interface::True {
                eta_i: medium.ior,
                eta_t: rest.map_or(AIR_IOR, |r| r.ior),
            }
        }
    }

    /// Records that the path went into `medium`'s solid (refraction or a false interface).
    pub fn enter(&mut self, medium: Medium) {
        if self.len < MAX_DEPTH {
            self.media[self.len] = MaybeUninit::new(medium);
            self.len += 1;
        }
    }

    /// Records a crossing ([`MediumStack::enter`] or [`MediumStack::exit`]).
    pub fn cross(&mut self, crossing: &Crossing) {
        match *crossing {
            Crossing::Enter(m) => self.enter(m),
            Crossing::Exit(material) => self.exit(material),
        }
    }

    /// The media after `crossing`.
    pub fn crossed(&self, crossing: &Crossing) -> MediumStack {
        let mut after = *self;
        after.cross(crossing);
        after
    }

    /// Records that the path left the solid of `material` (the latest entry of it).
    pub fn exit(&mut self, material: u32) {
        if let Some(i) = self.media().iter().rposition(|m| m.material == material) {
            // Usually the top (the solid entered last): no move, and no call to memmove.
            if i + 1 < self.len {
                self.media.copy_within(i + 1..self.len, i);
            }
            self.len -= 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn medium(material: u32, ior: f32, priority: i32) -> Medium {
        Medium {
            material,
            ior,
            absorption: Vec3::ZERO,
            priority,
        }
    }

    #[test]
    fn glass_alone_refracts_against_air() {
        let glass = medium(0, 1.5, 0);
        let mut s = MediumStack::new();
        assert_eq!(
            s.interface(&glass, true),
            Interface::True {
                eta_i: 1.0,
                eta_t: 1.5
            }
        );
        s.enter(glass);
        assert_eq!(s.current(), Some(&glass));
        assert_eq!(
            s.interface(&glass, false),
            Interface::True {
                eta_i: 1.5,
                eta_t: 1.0
            }
        );
        s.exit(0);
        assert!(s.current().is_none());
    }

    #[test]
    fn cognac_in_a_glass_refracts_at_one_point_five_over_one_point_three_six() {
        // The liquid's surface overlaps the glass wall; the glass has the higher priority.
        let glass = medium(0, 1.5, 2);
        let cognac = medium(1, 1.36, 1);
        let mut s = MediumStack::new();
        // Air -> outer glass wall.
        assert_eq!(
            s.interface(&glass, true),
            Interface::True {
                eta_i: 1.0,
                eta_t: 1.5
            }
        );
        s.enter(glass);
        // The liquid's surface, inside the wall: false.
        assert_eq!(s.interface(&cognac, true), Interface::False);
        s.enter(cognac);
        assert_eq!(s.current(), Some(&glass));
        // The inner glass surface: glass -> cognac.
        assert_eq!(
            s.interface(&glass, false),
            Interface::True {
                eta_i: 1.5,
                eta_t: 1.36
            }
        );
        s.exit(0);
        assert_eq!(s.current(), Some(&cognac));
        // Back: cognac -> glass at the inner glass surface.
        assert_eq!(
            s.interface(&glass, true),
            Interface::True {
                eta_i: 1.36,
                eta_t: 1.5
            }
        );
        s.enter(glass);
        // Leaving the liquid inside the wall: false.
        assert_eq!(s.interface(&cognac, false), Interface::False);
        s.exit(1);
        assert_eq!(
            s.interface(&glass, false),
            Interface::True {
                eta_i: 1.5,
                eta_t: 1.0
            }
        );
    }

    #[test]
    fn leaving_a_solid_inside_a_later_entered_equal_priority_solid_is_a_false_interface() {
        // Two overlapping solids of equal priority: the path enters a, then b (whose surface
        // lies inside a), so b is the medium in the overlap; leaving a there, it is in b on
        // both sides: no refraction. Then it leaves b into air.
        let a = medium(0, 3.0, 0);
        let b = medium(1, 1.2, 0);
        let mut s = MediumStack::new();
        s.enter(a);
        assert_eq!(
            s.interface(&b, true),
            Interface::True {
                eta_i: 3.0,
                eta_t: 1.2
            }
        );
        s.enter(b);
        assert_eq!(s.interface(&a, false), Interface::False);
        s.exit(0);
        assert_eq!(s.current(), Some(&b));
        assert_eq!(
            s.interface(&b, false),
            Interface::True {
                eta_i: 1.2,
                eta_t: 1.0
            }
        );
        // Leaving a solid the path was never recorded in (a stray hit) is still a real
        // boundary to what remains, unless a higher priority medium is present.
        let mut s = MediumStack::new();
        s.enter(b);
        assert_eq!(
            s.interface(&a, false),
            Interface::True {
                eta_i: 3.0,
                eta_t: 1.2
            }
        );
        s.enter(medium(2, 1.5, 5));
        assert_eq!(s.interface(&a, false), Interface::False);
    }

    #[test]
    fn equal_priorities_nest_like_a_stack_and_capacity_saturates() {
        let a = medium(0, 1.5, 0);
        let b = medium(1, 1.33, 0);
        let mut s = MediumStack::new();
        s.enter(a);
        assert_eq!(
            s.interface(&b, true),
            Interface::True {
                eta_i: 1.5,
                eta_t: 1.33
            }
        );
        s.enter(b);
        assert_eq!(
            s.interface(&b, false),
            Interface::True {
                eta_i: 1.33,
                eta_t: 1.5
            }
        );
        for i in 0..20 {
            s.enter(medium(10 + i, 1.1, 0));
        }
        assert_eq!(s.media().len(), MAX_DEPTH);
        s.exit(999); // not inside: no change
        assert_eq!(s.media().len(), MAX_DEPTH);
    }
}
