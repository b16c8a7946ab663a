//! The Dynamixel models adverb drives: each one's protocol, position resolution and the
//! control-table registers the driver reads and writes (from ROBOTIS's e-manual; docs/robots.md).

use super::Protocol;

/// A register of the control table: its address and width in bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Register {
    /// The first byte's address.
    pub address: u16,
    /// Bytes, little-endian.
    pub width: u8,
}

const fn reg(address: u16, width: u8) -> Register {
    Register { address, width }
}

/// The registers of one family of servos.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Table {
    /// The model number a ping and address 0 report.
    pub model_number: Register,
    /// The servo's id.
    pub id: Register,
    /// The baud rate code.
    pub baud: Register,
    /// The status return delay, in 2 µs units.
    pub return_delay: Register,
    /// The lowest goal position allowed (1.0: the CW angle limit).
    pub min_position: Register,
    /// The highest goal position allowed (1.0: the CCW angle limit).
    pub max_position: Register,
    /// 1: the motor holds its goal; 0: it is free.
    pub torque_enable: Register,
    /// Where the servo is asked to go.
    pub goal_position: Register,
    /// How fast it goes there (1.0: moving speed; 2.0: profile velocity); 0 is as fast as it can.
    pub speed: Register,
    /// 1 while it is moving.
    pub moving: Register,
    /// Where it is.
    pub present_position: Register,
    /// The control table's size: the first address past the last register.
    pub size: u16,
    /// The first address the host may not write (the EEPROM and RAM the driver uses are
    /// below it); a write from here on is refused.
    pub writable_end: u16,
}

/// AX and MX series on Protocol 1.0.
const TABLE_V1: Table = Table {
    model_number: reg(0, 2),
    id: reg(3, 1),
    baud: reg(4, 1),
    return_delay: reg(5, 1),
    min_position: reg(6, 2),
    max_position: reg(8, 2),
    torque_enable: reg(24, 1),
    goal_position: reg(30, 2),
    speed: reg(32, 2),
    present_position: reg(36, 2),
    moving: reg(46, 1),
    size: 50,
    writable_end: 36,
};

/// X series on Protocol 2.0.
const TABLE_X: Table = Table {
    model_number: reg(0, 2),
    id: reg(7, 1),
    baud: reg(8, 1),
    return_delay: reg(9, 1),
    max_position: reg(48, 4),
    min_position: reg(52, 4),
    torque_enable: reg(64, 1),
    speed: reg(112, 4),
    goal_position: reg(116, 4),
    moving: reg(122, 1),
    present_position: reg(132, 4),
    size: 147,
    writable_end: 120,
};

/// One servo model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    /// Its name as ROBOTIS writes it, e.g. `MX-28`.
    pub name: &'static str,
    /// The number a ping reports.
    pub number: u16,
    /// The protocol it speaks as shipped.
    pub protocol: Protocol,
    /// Positions over its range: 0 ..= `positions - 1`.
    pub positions: u32,
    /// The angle its positions span, degrees.
    pub range_deg: f64,
    /// Its control table.
    pub table: Table,
    /// Its speed register's unit, revolutions per minute.
    pub rpm_per_unit: f64,
}

/// The servo families: what their models share.
enum Family {
    /// AX: 1024 positions over 300°, Protocol 1.0.
    Ax,
    /// MX: 4096 positions over 360°, Protocol 1.0.
    Mx,
    /// X: 4096 positions over 360°, Protocol 2.0.
    X,
}

const fn family(name: &'static str, number: u16, family: Family) -> Model {
    let (protocol, positions, range_deg, table, rpm_per_unit) = match family {
        Family::Ax => (Protocol::V1, 1024, 300.0, TABLE_V1, 0.111),
        Family::Mx => (Protocol::V1, 4096, 360.0, TABLE_V1, 0.114),
        Family::X => (Protocol::V2, 4096, 360.0, TABLE_X, 0.229),
    };
    Model {
        name,
        number,
        protocol,
        positions,
        range_deg,
        table,
        rpm_per_unit,
    }
}

/// The models adverb knows.
pub const MODELS: &[Model] = &[
    family("AX-12", 12, Family::Ax),
    family("AX-18", 18, Family::Ax),
    family("MX-28", 29, Family::Mx),
    family("MX-64", 310, Family::Mx),
    family("MX-106", 320, Family::Mx),
    family("XL430-W250", 1060, Family::X),
    family("XM430-W210", 1030, Family::X),
    family("XM430-W350", 1020, Family::X),
];

impl Model {
    /// The model named `name` (`MX-28`; case and a trailing `A`, as in `AX-12A`, do not matter).
    pub fn named(name: &str) -> Option<&'static Model> {
        let name = name.to_ascii_uppercase();
        let name = name
            .strip_suffix('A')
            .filter(|n| n.starts_with("AX"))
            .unwrap_or(&name);
        MODELS.iter().find(|m| m.name == name)
    }

    /// The model a ping reported.
    pub fn numbered(number: u16) -> Option<&'static Model> {
        MODELS.iter().find(|m| m.number == number)
    }

    /// The position at the middle of the range: the servo's 0°.
    pub fn center(&self) -> u32 {
        self.positions / 2
    }

    /// Degrees per position step.
    pub fn step_deg(&self) -> f64 {
        self.range_deg / f64::from(self.positions)
    }

    /// The position of servo angle `deg` (0° at the centre), rounded, or `None` past the range.
    pub fn position(&self, deg: f64) -> Option<u32> {
        let p = (f64::from(self.center()) + deg / self.step_deg()).round();
        (deg.is_finite() && (0.0..f64::from(self.positions)).contains(&p)).then_some(p as u32)
    }

    /// The servo angle of `position`, degrees from the centre.
    pub fn degrees(&self, position: u32) -> f64 {
        (f64::from(position) - f64::from(self.center())) * self.step_deg()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions_and_angles_by_hand() {
        let mx = Model::named("mx-28").unwrap();
        // 4096 positions over 360°: 2048 is 0°, one step 0.087890625°, 90° is 2048 + 1024.
        assert_eq!(mx.position(0.0), Some(2048));
        assert_eq!(mx.position(90.0), Some(3072));
        assert_eq!(mx.position(-180.0), Some(0));
        assert_eq!(mx.position(180.0), None, "4096 is past the last position");
        assert_eq!(mx.degrees(1024), -90.0);
        let ax = Model::named("AX-12A").unwrap();
        // 1024 over 300° (0.29296875° a step): 512 is 0°, 149.8° is 511.3 steps on (1023),
        // 149.9° rounds to 1024, past the last.
        assert_eq!(ax.position(0.0), Some(512));
        assert_eq!(ax.position(149.8), Some(1023));
        assert_eq!(ax.position(149.9), None);
        assert_eq!(ax.position(f64::NAN), None);
        assert_eq!(Model::numbered(1030).unwrap().name, "XM430-W210");
        assert!(Model::named("XL-320").is_none());
    }
}
