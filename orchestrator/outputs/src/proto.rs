//! The run's own protobuf messages (`cosim.Signals`, `cosim.Qpos`): their schemas, made at run
//! time from the scenario's signals as a `FileDescriptorSet` (what MCAP and the Foxglove
//! WebSocket protocol carry as a `protobuf` schema), and their wire encoding.
//!
//! Every message is flat: `double` fields numbered from 1 in order, or one packed
//! `repeated double`. Flat top-level doubles are what Foxglove and PlotJuggler plot by path and
//! what Rerun's protobuf reader keeps as one struct field each. Encoding a row is a
//! copy of precomputed tags and the values' little-endian bytes: no generated code, no
//! per-message allocation.

use prost::Message as _;
use prost_types::field_descriptor_proto::{Label, Type};
use prost_types::source_code_info::Location;
use prost_types::{
    DescriptorProto, FieldDescriptorProto, FileDescriptorProto, FileDescriptorSet, SourceCodeInfo,
};

/// The package of the run's own messages.
pub const PACKAGE: &str = "cosim";

/// A field of a schema: its name (a protobuf identifier, see [`identifier`]), whether it is a
/// packed `repeated double`, and its comment (its unit and description: the schema's own
/// documentation, shown by tools that read `.proto` comments).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    pub name: String,
    pub repeated: bool,
    pub comment: String,
}

/// The serialized `FileDescriptorSet` of message `cosim.<message>`, its fields numbered 1, 2, …
/// in order, each with its leading comment (in the file's `source_code_info`, as `protoc
/// --include_source_info` keeps them).
pub fn schema(message: &str, fields: &[Field]) -> Vec<u8> {
    let field = |(j, f): (usize, &Field)| FieldDescriptorProto {
        name: Some(f.name.clone()),
        number: i32::try_from(j + 1).ok(),
        label: Some(if f.repeated {
            Label::Repeated
        } else {
            Label::Optional
        } as i32),
        r#type: Some(Type::Double as i32),
        json_name: Some(f.name.clone()),
        ..Default::default()
    };
    // Path to field j of message 0: FileDescriptorProto.message_type = 4, index 0,
    // DescriptorProto.field = 2, index j.
    let location = |(j, f): (usize, &Field)| Location {
        path: vec![4, 0, 2, i32::try_from(j).unwrap_or(i32::MAX)],
        span: vec![0, 0, 0],
        leading_comments: Some(format!(" {}\n", f.comment)),
        ..Default::default()
    };
    let file = FileDescriptorProto {
        name: Some(format!("{PACKAGE}/{message}.proto")),
        package: Some(PACKAGE.into()),
        message_type: vec![DescriptorProto {
            name: Some(message.into()),
            field: fields.iter().enumerate().map(field).collect(),
            ..Default::default()
        }],
        source_code_info: Some(SourceCodeInfo {
            location: fields.iter().enumerate().map(location).collect(),
        }),
        syntax: Some("proto3".into()),
        ..Default::default()
    };
    FileDescriptorSet { file: vec![file] }.encode_to_vec()
}

/// `name` as a protobuf identifier: every character but ASCII letters, digits and `_` becomes
/// `_`, and a leading digit gets a `_` before it (`plant.q[1]` → `plant_q_1_`).
pub fn identifier(name: &str) -> String {
    let mut out: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, '_');
    }
    out
}

/// Appends `v` as a base-128 varint.
pub fn varint(mut v: u64, out: &mut Vec<u8>) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// The key of field 1 as a `double`.
pub const KEY_1: &[u8] = &[(1 << 3) | 1];

/// The key of field `number` (1-based) with wire type 64-bit (a `double`).
pub fn double_key(number: usize) -> Vec<u8> {
    let mut key = Vec::with_capacity(5);
    varint(((number as u64) << 3) | 1, &mut key);
    key
}

/// Appends a `double` field: its key and the value's little-endian bytes (a non-finite value
/// as itself: protobuf doubles carry NaN and infinities).
pub fn double(key: &[u8], x: f64, out: &mut Vec<u8>) {
    out.extend_from_slice(key);
    out.extend_from_slice(&x.to_le_bytes());
}

/// Appends field `number` as a packed `repeated double`.
pub fn packed_doubles(number: usize, xs: &[f64], out: &mut Vec<u8>) {
    varint(((number as u64) << 3) | 2, out);
    varint((xs.len() * 8) as u64, out);
    for x in xs {
        out.extend_from_slice(&x.to_le_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use prost_types::FileDescriptorSet;

    #[test]
    fn identifiers_are_protobuf_names() {
        assert_eq!(identifier("plant.x"), "plant_x");
        assert_eq!(identifier("q[1]"), "q_1_");
        assert_eq!(identifier("1st"), "_1st");
        assert_eq!(identifier(""), "_");
    }

    #[test]
    fn a_row_encodes_as_prost_decodes_it() {
        // The reference decoder: prost's own, for a message of the same shape.
        #[derive(Clone, PartialEq, prost::Message)]
        struct Row {
            #[prost(double, tag = "1")]
            time: f64,
            #[prost(double, tag = "20")]
            far: f64,
            #[prost(double, repeated, tag = "21")]
            qpos: Vec<f64>,
        }
        let mut out = Vec::new();
        double(&double_key(1), 0.25, &mut out);
        double(&double_key(20), -3.5e-9, &mut out);
        packed_doubles(21, &[1.0, f64::NAN, 3.0], &mut out);
        let row = Row::decode(out.as_slice()).unwrap();
        assert_eq!((row.time, row.far), (0.25, -3.5e-9));
        assert_eq!(row.qpos.len(), 3);
        assert!(row.qpos[1].is_nan() && row.qpos[2] == 3.0);
    }

    #[test]
    fn the_schema_names_numbers_and_documents_every_field() {
        let fields = [
            Field {
                name: "time".into(),
                repeated: false,
                comment: "[s] simulation time".into(),
            },
            Field {
                name: "qpos".into(),
                repeated: true,
                comment: "[rad] joints".into(),
            },
        ];
        let set = FileDescriptorSet::decode(schema("Qpos", &fields).as_slice()).unwrap();
        let [file] = set.file.as_slice() else {
            panic!("one file")
        };
        assert_eq!(file.package(), "cosim");
        let message = &file.message_type[0];
        assert_eq!(message.name(), "Qpos");
        let numbered: Vec<_> = message
            .field
            .iter()
            .map(|f| (f.name(), f.number(), f.label()))
            .collect();
        assert_eq!(
            numbered,
            [("time", 1, Label::Optional), ("qpos", 2, Label::Repeated)]
        );
        let comments = &file.source_code_info.as_ref().unwrap().location;
        assert_eq!(comments[1].path, [4, 0, 2, 1]);
        assert_eq!(comments[1].leading_comments(), " [rad] joints\n");
    }
}
