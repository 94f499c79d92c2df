//! Which message type and MD5 sum a topic's publisher really sends: a TCPROS connection
//! header exchange with the wildcard MD5 `*` (the publisher answers with its own `type` and
//! `md5sum`), closed right after. The master only knows type names, so a definition that
//! changed under the same name is found here, before any arm moves.

use std::time::Duration;

use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

use super::ros1_master::XmlRpcClient;

/// What a publisher says about its topic.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PublisherHeader {
    pub type_name: String,
    pub md5sum: String,
}

/// Largest connection header accepted (message definitions are a few kB).
const MAX_HEADER: usize = 1 << 20;

/// Asks the first publisher of `topic` (node XML-RPC URI `node_uri`) for its header.
pub async fn probe(node_uri: &str, caller_id: &str, topic: &str, timeout: Duration) -> Result<PublisherHeader, String> {
    let node = XmlRpcClient::new(node_uri, caller_id, timeout).ok_or_else(|| format!("bad node URI {node_uri}"))?;
    let (host, port) = node.request_topic(topic).await?;
    let exchange = async {
        let mut s = TcpStream::connect((host.as_str(), port)).await.map_err(|e| format!("connect {host}:{port}: {e}"))?;
        let fields = [format!("callerid={caller_id}"), format!("topic={topic}"), "md5sum=*".into(), "type=*".into(), "message_definition=".into()];
        s.write_all(&encode_header(&fields)).await.map_err(|e| e.to_string())?;
        let mut len = [0u8; 4];
        s.read_exact(&mut len).await.map_err(|e| format!("reading the header: {e}"))?;
        let n = u32::from_le_bytes(len) as usize;
        if n > MAX_HEADER {
            return Err(format!("header of {n} bytes"));
        }
        let mut buf = vec![0u8; n];
        s.read_exact(&mut buf).await.map_err(|e| format!("reading the header: {e}"))?;
        Ok::<_, String>(buf)
    };
    let buf = tokio::time::timeout(timeout, exchange).await.map_err(|_| "no header within the timeout".to_string())??;
    let fields = decode_header(&buf)?;
    let get = |k: &str| fields.iter().find(|(f, _)| f == k).map(|(_, v)| v.clone());
    if let Some(e) = get("error") {
        return Err(format!("the publisher refused: {e}"));
    }
    Ok(PublisherHeader { type_name: get("type").unwrap_or_default(), md5sum: get("md5sum").unwrap_or_default() })
}

/// A TCPROS connection header: length-prefixed `key=value` fields after the total length.
pub fn encode_header(fields: &[String]) -> Vec<u8> {
    let mut body = Vec::new();
    for f in fields {
        body.extend_from_slice(&(f.len() as u32).to_le_bytes());
        body.extend_from_slice(f.as_bytes());
    }
    let mut out = (body.len() as u32).to_le_bytes().to_vec();
    out.extend(body);
    out
}

/// The fields of a header body (without the total length); errors on truncation.
pub fn decode_header(mut b: &[u8]) -> Result<Vec<(String, String)>, String> {
    let mut out = Vec::new();
    while !b.is_empty() {
        if b.len() < 4 {
            return Err("truncated header field length".into());
        }
        let n = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize;
        b = &b[4..];
        if n > b.len() {
            return Err("truncated header field".into());
        }
        let field = String::from_utf8_lossy(&b[..n]).into_owned();
        b = &b[n..];
        if let Some((k, v)) = field.split_once('=') {
            out.push((k.to_string(), v.to_string()));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_round_trip_and_truncation() {
        let h = encode_header(&["type=std_msgs/String".into(), "md5sum=992ce8a1687cec8c8bd883ec73ca41d1".into()]);
        let fields = decode_header(&h[4..]).unwrap();
        assert_eq!(fields[0], ("type".into(), "std_msgs/String".into()));
        assert!(decode_header(&h[4..h.len() - 3]).is_err());
        assert!(decode_header(&[200, 0, 0, 0, 1]).is_err());
    }
}
