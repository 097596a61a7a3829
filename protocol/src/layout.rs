//! The memory layout of every shared-memory payload, as a peer in another language must mirror
//! it (docs/protocol.md "Messages"): size, alignment, each field's offset, size and type, and
//! the iceoryx2 type name a service is opened with. `rubsim protocol-layouts` prints it as
//! JSON; the Python package's tests (`python/tests/test_layout.py`) hold their ctypes
//! structures against it, so a change on either side fails them.

use iceoryx2::prelude::ZeroCopySend;
use serde::Serialize;

use crate::ipc::Hello;
use crate::{ActuatorCommand, SensorFrame, PROTOCOL_VERSION};

/// One field of a payload.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Field {
    /// The field's name, as in the Rust structure.
    pub name: &'static str,
    /// Its offset from the start of the payload [bytes].
    pub offset: usize,
    /// Its size [bytes].
    pub size: usize,
    /// Its Rust type: `u64` or `f64`.
    pub kind: &'static str,
}

/// One payload type.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Layout {
    /// The Rust type's name (`SensorFrame`).
    pub rust_name: &'static str,
    /// The type name iceoryx2 opens the service with (`RubsimSensorFrame`): the one the
    /// `ZeroCopySend` derive's `type_name` attribute sets.
    pub type_name: &'static str,
    /// `size_of` [bytes].
    pub size: usize,
    /// `align_of` [bytes].
    pub align: usize,
    /// Every field, in declaration (and offset) order.
    pub fields: Vec<Field>,
}

/// What `rubsim protocol-layouts` prints.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Layouts {
    /// [`PROTOCOL_VERSION`], the one a peer's [`Hello`] must carry.
    pub protocol_version: u32,
    /// The payloads: sensor frame, actuator command, hello.
    pub types: Vec<Layout>,
}

/// The iceoryx2 type name of `T`.
fn type_name_of<T: ZeroCopySend>() -> &'static str {
    // SAFETY: reading the name has no precondition; the trait marks it unsafe because a peer
    // that opens a service under it must have the same layout, which is what this module states.
    unsafe { <T as ZeroCopySend>::type_name() }
}

/// The layout of a `#[repr(C)]` structure. Every field must be listed with its type: the
/// destructuring without `..` fails to compile when a field is added or removed, and the
/// typed binding when a field's type changes.
macro_rules! layout {
    ($ty:ident { $($field:ident: $kind:ident),* $(,)? }) => {{
        #[allow(dead_code)]
        fn every_field_listed_with_its_type(v: &$ty) {
            let $ty { $($field),* } = v;
            $(let _: &$kind = $field;)*
        }
        Layout {
            rust_name: stringify!($ty),
            type_name: type_name_of::<$ty>(),
            size: std::mem::size_of::<$ty>(),
            align: std::mem::align_of::<$ty>(),
            fields: vec![$(Field {
                name: stringify!($field),
                offset: std::mem::offset_of!($ty, $field),
                size: std::mem::size_of::<$kind>(),
                kind: stringify!($kind),
            }),*],
        }
    }};
}

/// The layouts of [`SensorFrame`], [`ActuatorCommand`] and [`Hello`], in that order.
pub fn layouts() -> Vec<Layout> {
    vec![
        layout!(SensorFrame {
            k: u64,
            t: f64,
            rotor_x: f64,
            rotor_y: f64,
            ring_x: f64,
            ring_y: f64,
            encoder_angle: f64
        }),
        layout!(ActuatorCommand { k: u64, current_x: f64, current_y: f64, phase: u64 }),
        layout!(Hello {
            protocol_version: u64,
            sensor_frame_size: u64,
            command_size: u64,
            dt_controller: f64,
            periods: u64,
            polls_after_send_ns: u64
        }),
    ]
}

/// The protocol version and every layout, for `rubsim protocol-layouts`.
pub fn all() -> Layouts {
    Layouts { protocol_version: PROTOCOL_VERSION, types: layouts() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layouts_are_packed_eight_byte_fields_with_the_rubsim_type_names() {
        let l = layouts();
        let summary: Vec<_> = l.iter().map(|t| (t.rust_name, t.type_name, t.size, t.align, t.fields.len())).collect();
        assert_eq!(
            summary,
            [
                ("SensorFrame", "RubsimSensorFrame", 56, 8, 7),
                ("ActuatorCommand", "RubsimActuatorCommand", 32, 8, 4),
                ("Hello", "RubsimHello", 48, 8, 6),
            ]
        );
        for t in &l {
            for (i, f) in t.fields.iter().enumerate() {
                assert_eq!((f.offset, f.size), (8 * i, 8), "{}.{}", t.rust_name, f.name);
            }
        }
        let command: Vec<_> = l[1].fields.iter().map(|f| (f.name, f.kind)).collect();
        assert_eq!(command, [("k", "u64"), ("current_x", "f64"), ("current_y", "f64"), ("phase", "u64")]);
        assert_eq!(l[2].fields[3].name, "dt_controller");
        assert_eq!(all().protocol_version, PROTOCOL_VERSION);
    }
}
