//! The server's side of the Foxglove WebSocket protocol (`foxglove.websocket.v1`), the part a
//! live data source needs: `serverInfo` and `advertise` (JSON text), `subscribe` and
//! `unsubscribe` from the client, and binary `messageData` frames.
//!
//! A binary `messageData` frame is the opcode `0x01`, the subscription id (u32, little
//! endian), the log time in nanoseconds (u64, little endian) and the message bytes.

use cosim_outputs::channels::ChannelSpec;

/// The WebSocket subprotocol clients ask for.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// The `messageData` opcode.
const MESSAGE_DATA: u8 = 0x01;

/// The protocol's channel id of the `c`-th channel (ids start at 1).
pub fn channel_id(c: usize) -> u32 {
    u32::try_from(c + 1).unwrap_or(u32::MAX)
}

/// The first message to every client.
pub fn server_info(name: &str, session: &str) -> String {
    serde_json::json!({
        "op": "serverInfo",
        "name": name,
        "capabilities": [],
        "supportedEncodings": [],
        "metadata": {},
        "sessionId": session,
    })
    .to_string()
}

/// The channels, as `advertise` lists them (JSON Schema text as the schema, JSON messages).
pub fn advertise(specs: &[ChannelSpec]) -> String {
    let channels: Vec<serde_json::Value> = specs
        .iter()
        .enumerate()
        .map(|(c, s)| {
            serde_json::json!({
                "id": channel_id(c),
                "topic": s.topic,
                "encoding": "json",
                "schemaName": s.schema_name,
                "schema": s.schema,
                "schemaEncoding": "jsonschema",
            })
        })
        .collect();
    serde_json::json!({ "op": "advertise", "channels": channels }).to_string()
}

/// A status message shown to the user (level 0 info, 1 warning, 2 error).
pub fn status(level: u8, message: &str) -> String {
    serde_json::json!({ "op": "status", "level": level, "message": message }).to_string()
}

/// What a client asked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClientOp {
    /// (subscription id, channel id) pairs.
    Subscribe(Vec<(u32, u32)>),
    /// Subscription ids.
    Unsubscribe(Vec<u32>),
    /// An operation this server does not offer (parameters, services, …), by name.
    Unsupported(String),
}

/// A client's text message that is not one: not JSON, or no `op`. Sent back to the client
/// as an error status, in these words.
#[derive(Debug, thiserror::Error)]
#[error("not a client message: {0}")]
pub struct ParseError(#[from] serde_json::Error);

/// Parses a client's text message.
pub fn parse_client(text: &str) -> Result<ClientOp, ParseError> {
    #[derive(serde::Deserialize)]
    struct Sub {
        id: u32,
        #[serde(rename = "channelId")]
        channel_id: u32,
    }
    #[derive(serde::Deserialize)]
    struct Message {
        op: String,
        #[serde(default)]
        subscriptions: Vec<Sub>,
        #[serde(default, rename = "subscriptionIds")]
        subscription_ids: Vec<u32>,
    }
    let m: Message = serde_json::from_str(text)?;
    Ok(match m.op.as_str() {
        "subscribe" => ClientOp::Subscribe(
            m.subscriptions
                .into_iter()
                .map(|s| (s.id, s.channel_id))
                .collect(),
        ),
        "unsubscribe" => ClientOp::Unsubscribe(m.subscription_ids),
        _ => ClientOp::Unsupported(m.op),
    })
}

/// A binary `messageData` frame.
pub fn message_data(subscription: u32, log_time_ns: u64, payload: &[u8]) -> Vec<u8> {
    let mut frame = Vec::with_capacity(13 + payload.len());
    frame.push(MESSAGE_DATA);
    frame.extend_from_slice(&subscription.to_le_bytes());
    frame.extend_from_slice(&log_time_ns.to_le_bytes());
    frame.extend_from_slice(payload);
    frame
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn client_operations_parse() {
        let sub =
            r#"{"op":"subscribe","subscriptions":[{"id":3,"channelId":1},{"id":4,"channelId":2}]}"#;
        assert_eq!(
            parse_client(sub).unwrap(),
            ClientOp::Subscribe(vec![(3, 1), (4, 2)])
        );
        let unsub = r#"{"op":"unsubscribe","subscriptionIds":[3]}"#;
        assert_eq!(parse_client(unsub).unwrap(), ClientOp::Unsubscribe(vec![3]));
        assert_eq!(
            parse_client(r#"{"op":"getParameters","parameterNames":[]}"#).unwrap(),
            ClientOp::Unsupported("getParameters".into())
        );
        assert!(parse_client("[]").is_err());
    }

    #[test]
    fn message_data_is_opcode_subscription_time_payload() {
        let f = message_data(7, 1_500_000_000, b"{}");
        assert_eq!(f[0], 1);
        assert_eq!(u32::from_le_bytes(f[1..5].try_into().unwrap()), 7);
        assert_eq!(
            u64::from_le_bytes(f[5..13].try_into().unwrap()),
            1_500_000_000
        );
        assert_eq!(&f[13..], b"{}");
    }
}
