//! The server's side of the Foxglove WebSocket protocol (`foxglove.websocket.v1`), in the SDK's
//! own message types (`foxglove::ws_protocol`): `serverInfo`, `advertise` (a protobuf schema
//! goes base64-encoded, as the protocol wants), `status`, the binary `messageData` frame, and
//! the client's `subscribe` / `unsubscribe`. Only the transport is this crate's ([`super::server`]),
//! for its counted drops.

use foxglove::ws_protocol::client::ClientMessage;
use foxglove::ws_protocol::server::status::Level;
use foxglove::ws_protocol::server::{Advertise, Channel, MessageData, ServerInfo, Status};
use foxglove::ws_protocol::{BinaryMessage as _, JsonMessage as _};

use cosim_outputs::channels::ChannelSpec;

/// The WebSocket subprotocol clients ask for.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";

/// The protocol's channel id of the `c`-th channel (ids start at 1).
pub fn channel_id(c: usize) -> u64 {
    c as u64 + 1
}

/// The first message to every client.
pub fn server_info(name: &str, session: &str) -> String {
    ServerInfo::new(name).with_session_id(session).to_string()
}

/// A channel spec the SDK cannot advertise (a schema its encoding cannot carry).
#[derive(Debug, thiserror::Error)]
#[error("cannot advertise channel '{topic}': {source}")]
pub struct AdvertiseError {
    topic: String,
    #[source]
    source: foxglove::ws_protocol::schema::EncodeError,
}

/// The channels, as `advertise` lists them.
pub fn advertise(specs: &[ChannelSpec]) -> Result<String, AdvertiseError> {
    let channels = specs
        .iter()
        .enumerate()
        .map(|(c, s)| {
            Channel::builder(channel_id(c), s.topic.as_str(), s.message_encoding.as_str())
                .with_schema(foxglove::ws_protocol::schema::Schema::new(
                    s.schema_name.as_str(),
                    s.schema_encoding.as_str(),
                    s.schema.as_slice(),
                ))
                .with_metadata(s.metadata.clone())
                .build()
                .map_err(|source| AdvertiseError {
                    topic: s.topic.clone(),
                    source,
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Advertise::new(channels).to_string())
}

/// A status message shown to the user.
pub fn warning(message: &str) -> String {
    Status::new(Level::Warning, message).to_string()
}

/// An error status.
pub fn error(message: &str) -> String {
    Status::new(Level::Error, message).to_string()
}

/// What a client asked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ClientOp {
    /// (subscription id, channel id) pairs.
    Subscribe(Vec<(u32, u64)>),
    /// Subscription ids.
    Unsubscribe(Vec<u32>),
    /// An operation this server does not offer (parameters, services, …).
    Unsupported,
}

/// Parses a client's text message.
pub fn parse_client(text: &str) -> Result<ClientOp, foxglove::ws_protocol::ParseError> {
    Ok(match ClientMessage::parse_json(text)? {
        ClientMessage::Subscribe(s) => ClientOp::Subscribe(
            s.subscriptions
                .into_iter()
                .map(|s| (s.id, s.channel_id))
                .collect(),
        ),
        ClientMessage::Unsubscribe(u) => ClientOp::Unsubscribe(u.subscription_ids),
        _ => ClientOp::Unsupported,
    })
}

/// A binary `messageData` frame.
pub fn message_data(subscription: u32, log_time_ns: u64, payload: &[u8]) -> Vec<u8> {
    MessageData::new(subscription, log_time_ns, payload).to_bytes()
}

#[cfg(test)]
mod tests {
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
            ClientOp::Unsupported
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
