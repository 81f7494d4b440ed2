//! The discrete modes of a wheel/rail contact element and what its switching functions
//! guard: each wheel's contact state ([`WheelMode`], packed two to an element mode) and the
//! guards' typed identity ([`ContactGuard`]), which the element's event records carry as tags.

use super::Side;

/// Contact state of one wheel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WheelMode {
    /// Single-point contact on the tread (the only mode of single-point profiles).
    Tread,
    /// Tread and flange in contact, the rail following the wheelset.
    TwoPoint,
    /// Flange only (the tread has unloaded: wheel climb).
    Flange,
}

impl WheelMode {
    fn from_code(c: u32) -> Self {
        match c {
            1 => WheelMode::TwoPoint,
            2 => WheelMode::Flange,
            _ => WheelMode::Tread,
        }
    }
    /// Its code in the element mode and in the `mode` output channel (0 tread, 1 two-point,
    /// 2 flange).
    pub(super) fn code(self) -> u32 {
        match self {
            WheelMode::Tread => 0,
            WheelMode::TwoPoint => 1,
            WheelMode::Flange => 2,
        }
    }
    /// Short label: `1pt` (tread), `2pt` (tread and flange), `flange`.
    pub fn label(self) -> &'static str {
        match self {
            WheelMode::Tread => "1pt",
            WheelMode::TwoPoint => "2pt",
            WheelMode::Flange => "flange",
        }
    }
}

/// Split the element mode into the left and right wheel modes.
pub fn wheel_modes(mode: u32) -> (WheelMode, WheelMode) {
    (
        WheelMode::from_code(mode % 3),
        WheelMode::from_code(mode / 3),
    )
}

/// The element mode of the left and right wheel modes (the inverse of [`wheel_modes`]).
pub(super) fn pack(l: WheelMode, r: WheelMode) -> u32 {
    l.code() + 3 * r.code()
}

/// What a switching function of a wheel/rail contact guards: the element's event records
/// carry it as their tag ([`ContactGuard::tag`], [`ContactGuard::from_tag`]), so a caller
/// knows which wheel did what without parsing the switch's name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactGuard {
    /// The tread-contact wheel reaches its flange clearance (two-point contact begins).
    Clearance(Side),
    /// The flange's normal force falls to zero in two-point contact (back to the tread).
    FlangeLoad(Side),
    /// The tread's normal force falls to zero in two-point contact (flange-only contact).
    TreadLoad(Side),
    /// A flange-only wheel returns to its flange clearance (two-point contact again).
    ClearanceFromFlange(Side),
    /// The wheel's only contact patch unloads (single-point tread or flange-only contact):
    /// lift-off, which ends the run (continuous contact is a modelling assumption).
    Lift(Side),
    /// Compliant flange contact: the net excursion returns to the flange clearance (the
    /// flange's normal approach, and its force, fall to zero).
    FlangeOpens(Side),
}

impl ContactGuard {
    /// The wheel it concerns.
    pub fn side(self) -> Side {
        match self {
            ContactGuard::Clearance(s)
            | ContactGuard::FlangeLoad(s)
            | ContactGuard::TreadLoad(s)
            | ContactGuard::ClearanceFromFlange(s)
            | ContactGuard::Lift(s)
            | ContactGuard::FlangeOpens(s) => s,
        }
    }
    /// Its code as a switch tag: kind times two plus the side (left 0, right 1), from 1.
    pub fn tag(self) -> u32 {
        let kind = match self {
            ContactGuard::Clearance(_) => 0,
            ContactGuard::FlangeLoad(_) => 1,
            ContactGuard::TreadLoad(_) => 2,
            ContactGuard::ClearanceFromFlange(_) => 3,
            ContactGuard::Lift(_) => 4,
            ContactGuard::FlangeOpens(_) => 5,
        };
        1 + 2 * kind + u32::from(self.side() == Side::Right)
    }
    /// The guard of a switch tag ([`ContactGuard::tag`]); `None` for a tag it never gives.
    pub fn from_tag(tag: u32) -> Option<Self> {
        let t = tag.checked_sub(1)?;
        let side = if t % 2 == 0 { Side::Left } else { Side::Right };
        Some(match t / 2 {
            0 => ContactGuard::Clearance(side),
            1 => ContactGuard::FlangeLoad(side),
            2 => ContactGuard::TreadLoad(side),
            3 => ContactGuard::ClearanceFromFlange(side),
            4 => ContactGuard::Lift(side),
            5 => ContactGuard::FlangeOpens(side),
            _ => return None,
        })
    }
}
