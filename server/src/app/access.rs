//! Who may do what: on loopback everyone may control; on any other address creating,
//! changing and driving sessions needs the server's token, watching does not.

use axum::http::HeaderMap;
use std::net::SocketAddr;

/// A server that would be open to the network without a token.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "binding to {addr} (not loopback) requires --token: without one anybody on the network \
     could drive the robot"
)]
pub struct NeedsToken {
    /// The address asked for.
    pub addr: SocketAddr,
}

/// The server's access policy.
#[derive(Clone, Debug)]
pub struct Access {
    token: Option<String>,
    open: bool,
}

impl Access {
    /// The policy for a server bound to `addr`; a non-loopback address needs a token.
    pub fn new(addr: SocketAddr, token: Option<String>) -> Result<Self, NeedsToken> {
        let token = token.filter(|t| !t.is_empty());
        let loopback = addr.ip().is_loopback();
        if !loopback && token.is_none() {
            return Err(NeedsToken { addr });
        }
        Ok(Self {
            open: loopback && token.is_none(),
            token,
        })
    }

    /// Whether a request with these headers (or `?token=`) may create, change or drive
    /// sessions: always on an open loopback server, otherwise with the token as
    /// `Authorization: Bearer …` or the `token` query parameter.
    pub fn allows(&self, headers: &HeaderMap, query_token: Option<&str>) -> bool {
        if self.open {
            return true;
        }
        let Some(token) = &self.token else {
            return false;
        };
        let bearer = headers
            .get(axum::http::header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "));
        bearer
            .or(query_token)
            .is_some_and(|t| constant_time_eq(t, token))
    }
}

/// Compares two strings in time independent of where they first differ.
fn constant_time_eq(a: &str, b: &str) -> bool {
    a.len() == b.len()
        && a.bytes()
            .zip(b.bytes())
            .fold(0u8, |acc, (x, y)| acc | (x ^ y))
            == 0
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::http::HeaderValue;

    #[test]
    fn loopback_is_open_other_addresses_need_a_token() {
        let lo: SocketAddr = "127.0.0.1:8080".parse().unwrap();
        let any: SocketAddr = "0.0.0.0:8080".parse().unwrap();
        assert!(Access::new(lo, None)
            .unwrap()
            .allows(&HeaderMap::new(), None));
        let err = Access::new(any, None).unwrap_err().to_string();
        assert!(err.contains("requires --token"), "{err}");
        let a = Access::new(any, Some("s3cret".into())).unwrap();
        assert!(!a.allows(&HeaderMap::new(), None));
        assert!(!a.allows(&HeaderMap::new(), Some("wrong")));
        assert!(a.allows(&HeaderMap::new(), Some("s3cret")));
        let mut h = HeaderMap::new();
        h.insert("authorization", HeaderValue::from_static("Bearer s3cret"));
        assert!(a.allows(&h, None));
        let guarded = Access::new(lo, Some("t".into())).unwrap();
        assert!(!guarded.allows(&HeaderMap::new(), None));
    }
}
