//! The checks made against the ROS 1 master before anything is sent: every topic the backend
//! reads has a publisher with the expected type name and MD5 sum, and every command topic has
//! a subscriber (the dVRK) that connects once advertised. Each failure names the topic and the
//! configuration field it came from.

use std::time::{Duration, Instant};

use super::md5_probe;
use super::ros1_master::XmlRpcClient;
use crate::config::DvrkConfig;
use crate::error::DvrkError;

/// Whether the backend reads or writes a topic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TopicRole {
    Subscribe,
    Publish,
}

/// One topic to check.
#[derive(Debug, Clone)]
pub struct Check {
    pub topic: String,
    /// The configuration field it comes from.
    pub field: String,
    pub role: TopicRole,
    pub type_name: &'static str,
    pub md5: &'static str,
    /// A missing optional topic is not an error (its type is still checked when it exists).
    pub required: bool,
}

/// Runs the master checks.
pub async fn check_topics(cfg: &DvrkConfig, checks: &[Check]) -> Result<(), DvrkError> {
    let (uri, origin) = cfg.master();
    let timeout = Duration::from_secs_f64(cfg.connect_timeout_s);
    let caller = format!("/{}_check", cfg.node_name.trim_start_matches('/'));
    let master = XmlRpcClient::new(&uri, &caller, timeout).ok_or_else(|| DvrkError::Master { uri: uri.clone(), origin: origin.clone(), reason: "not an http://host:port URI".into() })?;
    let state = master.system_state().await.map_err(|reason| DvrkError::Master { uri: uri.clone(), origin: origin.clone(), reason })?;
    let types = master.topic_types().await.map_err(|reason| DvrkError::Master { uri: uri.clone(), origin: origin.clone(), reason })?;
    let type_of = |t: &str| types.iter().find(|(n, _)| n == t).map(|(_, ty)| ty.clone());
    for c in checks {
        match c.role {
            TopicRole::Subscribe => {
                let pubs = state.publishers_of(&c.topic);
                if pubs.is_empty() {
                    if c.required {
                        return Err(DvrkError::MissingTopic { topic: c.topic.clone(), field: c.field.clone(), uri: uri.clone(), hint: hint(&c.field) });
                    }
                    continue;
                }
                if let Some(found) = type_of(&c.topic)
                    && found != c.type_name
                    && found != "*"
                {
                    return Err(DvrkError::WrongType { topic: c.topic.clone(), field: c.field.clone(), found, expected: c.type_name.into() });
                }
                // The master knows names only: ask the publisher for its definition's MD5.
                let node_uri = master.lookup_node(&pubs[0]).await;
                match node_uri {
                    Ok(node_uri) => match md5_probe::probe(&node_uri, &caller, &c.topic, timeout).await {
                        Ok(h) if h.type_name != c.type_name && !h.type_name.is_empty() && h.type_name != "*" => {
                            return Err(DvrkError::WrongType { topic: c.topic.clone(), field: c.field.clone(), found: h.type_name, expected: c.type_name.into() });
                        }
                        Ok(h) if h.md5sum != c.md5 && h.md5sum != "*" => {
                            return Err(DvrkError::Md5Mismatch {
                                topic: c.topic.clone(),
                                field: c.field.clone(),
                                type_name: c.type_name.into(),
                                found: h.md5sum,
                                expected: c.md5.into(),
                            });
                        }
                        Ok(_) => {}
                        Err(e) => tracing::debug!("{}: could not ask the publisher for its MD5 sum: {e}", c.topic),
                    },
                    Err(e) => tracing::debug!("{}: cannot look up publisher {}: {e}", c.topic, pubs[0]),
                }
            }
            TopicRole::Publish => {
                if state.subscribers_of(&c.topic).is_empty() {
                    return Err(DvrkError::NoSubscriber { topic: c.topic.clone(), field: c.field.clone(), uri: uri.clone(), hint: hint(&c.field) });
                }
                if let Some(found) = type_of(&c.topic)
                    && found != c.type_name
                    && found != "*"
                {
                    return Err(DvrkError::WrongType { topic: c.topic.clone(), field: c.field.clone(), found, expected: c.type_name.into() });
                }
            }
        }
    }
    Ok(())
}

fn hint(field: &str) -> String {
    if field.starts_with("arms.") {
        "is the dVRK console running with this arm, and is the namespace right?".into()
    } else {
        "is the camera pipeline running, and is the topic name right?".into()
    }
}

/// Waits until a command topic's subscriber (the dVRK) has connected to our publisher; a
/// subscriber that never connects usually refused our MD5 sum.
pub async fn wait_for_subscriber(topic: &str, field: &str, connected: impl Fn() -> bool, timeout: Duration, cfg: &DvrkConfig) -> Result<(), DvrkError> {
    let end = Instant::now() + timeout;
    while !connected() {
        if Instant::now() > end {
            return Err(DvrkError::NoSubscriber {
                topic: topic.into(),
                field: field.into(),
                uri: cfg.master().0,
                hint: format!(
                    "a node subscribes to it but did not connect within {:.1} s (a different message definition, i.e. an MD5 mismatch, or an unreachable host)",
                    timeout.as_secs_f64()
                ),
            });
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    Ok(())
}
