//! The discrete modes of an elastic contact: each of a wheelset's (up to) four patches is free,
//! in contact, or separating faster than its damping allows, and the typed identity of the
//! switching functions between them ([`PatchGuard`]), which event records carry as tags.

use crate::wheel_rail_contact::Side;

/// State of one contact patch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PatchState {
    /// Not in contact: the wheel's region is clear of its rail (or overlaps it only since the
    /// last event, never for longer than the event locator's overshoot).
    Free,
    /// In contact: the normal force follows Hertz's law (with damping) on the approach.
    Contact,
    /// Overlapping but separating so fast that the damped law would pull (`1 + alpha d' < 0`):
    /// the force is zero until the approach ends or the pull does.
    Separating,
}

impl PatchState {
    fn code(self) -> u32 {
        match self {
            PatchState::Free => 0,
            PatchState::Contact => 1,
            PatchState::Separating => 2,
        }
    }
    fn from_code(c: u32) -> Self {
        match c {
            1 => PatchState::Contact,
            2 => PatchState::Separating,
            _ => PatchState::Free,
        }
    }
}

/// Number of patch slots: left tread, left flange, right tread, right flange.
pub const SLOTS: usize = 4;

/// The slot of `side`'s region `region` (0 tread, 1 flange).
pub fn slot(side: Side, region: usize) -> usize {
    2 * usize::from(side == Side::Right) + region
}

/// The side and region of a slot.
pub fn slot_side(slot: usize) -> (Side, usize) {
    (if slot < 2 { Side::Left } else { Side::Right }, slot % 2)
}

/// The four patch states of an element mode.
pub fn patch_states(mode: u32) -> [PatchState; SLOTS] {
    let mut m = mode;
    [0; SLOTS].map(|_| {
        let s = PatchState::from_code(m % 3);
        m /= 3;
        s
    })
}

/// The element mode of four patch states (the inverse of [`patch_states`]).
pub fn pack(states: &[PatchState; SLOTS]) -> u32 {
    states.iter().rev().fold(0, |m, s| 3 * m + s.code())
}

/// What a wheel touches in an element mode: `1pt` (its tread), `2pt` (tread and flange),
/// `flange` (its flange only), `lifted` (nothing).
pub fn wheel_label(mode: u32, side: Side) -> &'static str {
    let st = patch_states(mode);
    let on = |r| st[slot(side, r)] == PatchState::Contact;
    match (on(0), on(1)) {
        (true, false) => "1pt",
        (true, true) => "2pt",
        (false, true) => "flange",
        (false, false) => "lifted",
    }
}

/// Code of [`wheel_label`] in the `mode` output channel: 0 tread, 1 two-point, 2 flange (as
/// the rigid contact's), 3 lifted.
pub fn wheel_code(mode: u32, side: Side) -> u32 {
    match wheel_label(mode, side) {
        "1pt" => 0,
        "2pt" => 1,
        "flange" => 2,
        _ => 3,
    }
}

/// The kind of a patch's switching function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GuardKind {
    /// A free patch's gap closes (contact onset, a landing).
    Touch,
    /// A patch in contact: its approach falls to zero (contact loss, a lift-off).
    Release,
    /// A patch in contact: the damped law starts to pull (`1 + alpha d'` falls to zero).
    Pull,
    /// A separating patch's approach falls to zero (free).
    Clear,
    /// A separating patch's pull ends (`1 + alpha d'` rises to zero: contact again).
    Push,
}

/// A switching function of an elastic contact: its patch and kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PatchGuard {
    /// The wheel.
    pub side: Side,
    /// Its region: 0 tread, 1 flange.
    pub region: usize,
    /// What it guards.
    pub kind: GuardKind,
}

const KINDS: [GuardKind; 5] = [
    GuardKind::Touch,
    GuardKind::Release,
    GuardKind::Pull,
    GuardKind::Clear,
    GuardKind::Push,
];

/// Offset of the elastic contact's tags, above every tag of the rigid contact's
/// [`crate::wheel_rail_contact::ContactGuard`], so the two never read as each other.
const TAG_BASE: u32 = 100;

impl PatchGuard {
    /// Its tag: above 100, `100 + 4 kind + slot`.
    pub fn tag(self) -> u32 {
        let kind = KINDS.iter().position(|&k| k == self.kind).unwrap_or(0) as u32;
        TAG_BASE + 4 * kind + slot(self.side, self.region) as u32
    }
    /// The guard of a tag ([`PatchGuard::tag`]); `None` for a tag it never gives.
    pub fn from_tag(tag: u32) -> Option<Self> {
        let t = tag.checked_sub(TAG_BASE)?;
        let kind = *KINDS.get((t / 4) as usize)?;
        let (side, region) = slot_side((t % 4) as usize);
        Some(PatchGuard { side, region, kind })
    }
    /// The patch state the guard leads to.
    pub fn target(self) -> PatchState {
        match self.kind {
            GuardKind::Touch | GuardKind::Push => PatchState::Contact,
            GuardKind::Release | GuardKind::Clear => PatchState::Free,
            GuardKind::Pull => PatchState::Separating,
        }
    }
    /// A name for reports, e.g. `left flange lands (contact onset)`.
    pub fn describe(self) -> String {
        let patch = format!(
            "{} {}",
            self.side.name(),
            if self.region == 0 { "tread" } else { "flange" }
        );
        match self.kind {
            GuardKind::Touch => format!("{patch} touches its rail (contact onset)"),
            GuardKind::Release => format!("{patch} leaves its rail (contact loss)"),
            GuardKind::Pull => format!("{patch} separates faster than its damping allows"),
            GuardKind::Clear => format!("{patch} clears its rail after a fast separation"),
            GuardKind::Push => format!("{patch} pushes again while overlapping"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn modes_and_tags_round_trip() {
        for mode in 0..81 {
            assert_eq!(pack(&patch_states(mode)), mode);
        }
        for side in Side::BOTH {
            for region in 0..2 {
                for kind in KINDS {
                    let g = PatchGuard { side, region, kind };
                    assert_eq!(PatchGuard::from_tag(g.tag()), Some(g));
                    assert!(g.tag() > 12, "rigid tags are 1..=12");
                }
            }
        }
        let st = [
            PatchState::Contact,
            PatchState::Contact,
            PatchState::Free,
            PatchState::Separating,
        ];
        let m = pack(&st);
        assert_eq!(wheel_label(m, Side::Left), "2pt");
        assert_eq!(wheel_label(m, Side::Right), "lifted");
        assert_eq!(wheel_code(m, Side::Right), 3);
    }
}
