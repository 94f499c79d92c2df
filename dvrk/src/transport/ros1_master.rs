//! A small XML-RPC client for the ROS 1 master and node APIs the checks need and
//! roslibrust does not expose: `getSystemState` (who publishes and subscribes what),
//! `getTopicTypes`, `lookupNode` and a node's `requestTopic` (where its TCPROS server is).
//! HTTP/1.0 over a plain TCP connection, each call bounded by a timeout.

use std::time::Duration;

use serde_xmlrpc::Value;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

/// Who publishes and who subscribes each topic.
#[derive(Debug, Clone, Default)]
pub struct SystemState {
    pub publishers: Vec<(String, Vec<String>)>,
    pub subscribers: Vec<(String, Vec<String>)>,
}

impl SystemState {
    /// The nodes publishing `topic`.
    pub fn publishers_of(&self, topic: &str) -> &[String] {
        self.publishers.iter().find(|(t, _)| t == topic).map(|(_, n)| n.as_slice()).unwrap_or(&[])
    }
    /// The nodes subscribed to `topic`.
    pub fn subscribers_of(&self, topic: &str) -> &[String] {
        self.subscribers.iter().find(|(t, _)| t == topic).map(|(_, n)| n.as_slice()).unwrap_or(&[])
    }
}

/// An XML-RPC endpoint (`http://host:port/`).
#[derive(Debug, Clone)]
pub struct XmlRpcClient {
    host_port: String,
    caller_id: String,
    timeout: Duration,
}

impl XmlRpcClient {
    /// A client of `uri` calling as `caller_id`; None when the URI is not `http://host:port[/]`.
    pub fn new(uri: &str, caller_id: &str, timeout: Duration) -> Option<Self> {
        let rest = uri.strip_prefix("http://")?;
        let host_port = rest.split('/').next()?.to_string();
        if host_port.is_empty() {
            return None;
        }
        let host_port = if host_port.contains(':') { host_port } else { format!("{host_port}:80") };
        Some(XmlRpcClient { host_port, caller_id: caller_id.to_string(), timeout })
    }

    async fn call_raw(&self, method: &str, mut args: Vec<Value>) -> Result<String, String> {
        args.insert(0, Value::String(self.caller_id.clone()));
        let body = serde_xmlrpc::request_to_string(method, args).map_err(|e| e.to_string())?;
        let io = async {
            let mut s = TcpStream::connect(&self.host_port).await.map_err(|e| e.to_string())?;
            let req = format!(
                "POST / HTTP/1.0\r\nHost: {}\r\nUser-Agent: reel\r\nContent-Type: text/xml\r\nContent-Length: {}\r\n\r\n{body}",
                self.host_port,
                body.len()
            );
            s.write_all(req.as_bytes()).await.map_err(|e| e.to_string())?;
            let mut out = Vec::new();
            s.read_to_end(&mut out).await.map_err(|e| e.to_string())?;
            Ok::<_, String>(out)
        };
        let out = tokio::time::timeout(self.timeout, io).await.map_err(|_| format!("no answer within {:.1} s", self.timeout.as_secs_f64()))??;
        let text = String::from_utf8_lossy(&out);
        let body = text.split_once("\r\n\r\n").map(|(_, b)| b).ok_or("malformed HTTP answer")?;
        Ok(body.to_string())
    }

    /// Calls `method` and returns the data of a `[code, message, data]` answer with code 1.
    async fn call<T: serde::de::DeserializeOwned>(&self, method: &str, args: Vec<Value>) -> Result<T, String> {
        let body = self.call_raw(method, args).await?;
        let (code, msg, data): (i32, String, Value) = serde_xmlrpc::response_from_str(&body).map_err(|e| format!("{method}: {e}"))?;
        if code != 1 {
            return Err(format!("{method}: {msg}"));
        }
        serde_xmlrpc::from_value(data).map_err(|e| format!("{method}: {e}"))
    }

    /// The master's `getSystemState`.
    pub async fn system_state(&self) -> Result<SystemState, String> {
        let v: Vec<Vec<(String, Vec<String>)>> = self.call("getSystemState", vec![]).await?;
        let mut it = v.into_iter();
        Ok(SystemState { publishers: it.next().unwrap_or_default(), subscribers: it.next().unwrap_or_default() })
    }

    /// The master's `getTopicTypes`: (topic, type) for every known topic.
    pub async fn topic_types(&self) -> Result<Vec<(String, String)>, String> {
        self.call("getTopicTypes", vec![]).await
    }

    /// The master's `lookupNode`: the node's XML-RPC URI.
    pub async fn lookup_node(&self, node: &str) -> Result<String, String> {
        self.call("lookupNode", vec![Value::String(node.to_string())]).await
    }

    /// A node's `requestTopic` for TCPROS: the (host, port) of its topic server.
    pub async fn request_topic(&self, topic: &str) -> Result<(String, u16), String> {
        let protocols = Value::Array(vec![Value::Array(vec![Value::String("TCPROS".into())])]);
        let (proto, host, port): (String, String, i32) = self.call("requestTopic", vec![Value::String(topic.to_string()), protocols]).await?;
        if proto != "TCPROS" {
            return Err(format!("requestTopic: the node offers {proto}, not TCPROS"));
        }
        let port = u16::try_from(port).map_err(|_| format!("requestTopic: bad port {port}"))?;
        Ok((host, port))
    }
}
