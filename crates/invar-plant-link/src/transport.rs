//! One datagram per message over a Unix datagram socket (one machine, the lowest latency) or
//! UDP (another machine, or a simulator that speaks only UDP). The side that binds a known
//! address is the plant; the host connects to it from an address of its own.

use crate::message::{LinkError, MAX_MESSAGE, Message};
use std::net::{SocketAddr, UdpSocket};
use std::os::fd::{AsRawFd, RawFd};
use std::os::unix::net::UnixDatagram;
use std::path::PathBuf;
use std::str::FromStr;
use std::time::Duration;

/// Where a plant listens: `unix:/path/to/socket` or `udp:HOST:PORT`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EndpointAddress {
    /// A Unix datagram socket at this path.
    Unix(PathBuf),
    /// A UDP socket at this address.
    Udp(SocketAddr),
}

impl FromStr for EndpointAddress {
    type Err = TransportError;

    fn from_str(s: &str) -> Result<EndpointAddress, TransportError> {
        let bad = |why: &str| TransportError::Address {
            address: s.to_string(),
            why: why.to_string(),
        };
        if let Some(path) = s.strip_prefix("unix:") {
            if path.is_empty() {
                return Err(bad("a path is needed after `unix:`"));
            }
            return Ok(EndpointAddress::Unix(PathBuf::from(path)));
        }
        if let Some(addr) = s.strip_prefix("udp:") {
            return addr
                .parse()
                .map(EndpointAddress::Udp)
                .map_err(|_| bad("`udp:` needs HOST:PORT with a numeric host, e.g. udp:127.0.0.1:9870"));
        }
        Err(bad("`unix:PATH` or `udp:HOST:PORT` expected"))
    }
}

impl std::fmt::Display for EndpointAddress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EndpointAddress::Unix(p) => write!(f, "unix:{}", p.display()),
            EndpointAddress::Udp(a) => write!(f, "udp:{a}"),
        }
    }
}

/// Why a message could not be sent or received.
#[derive(Debug, thiserror::Error)]
pub enum TransportError {
    /// An address that is neither `unix:PATH` nor `udp:HOST:PORT`.
    #[error("endpoint `{address}`: {why}")]
    Address {
        /// The address as given.
        address: String,
        /// What is wrong with it.
        why: String,
    },
    /// The socket failed.
    #[error("{what} {address}: {source}")]
    Io {
        /// What was being done.
        what: &'static str,
        /// The endpoint.
        address: String,
        /// The system's error.
        source: std::io::Error,
    },
    /// A datagram that is not a message of this protocol.
    #[error("from {address}: {source}")]
    Message {
        /// The endpoint.
        address: String,
        /// What is wrong with the bytes.
        source: LinkError,
    },
    /// A send before any peer is known (a bound endpoint answers whoever wrote last).
    #[error("{0}: no peer yet (nothing received)")]
    NoPeer(String),
}

enum Socket {
    Unix(UnixDatagram),
    Udp(UdpSocket),
}

/// Where a bound endpoint's answers go: whoever wrote to it last.
enum Peer {
    None,
    Unix(PathBuf),
    Udp(SocketAddr),
    /// A connected socket: its one peer.
    Connected,
}

/// One side of a session: a socket, its peer and a buffer of one message. Sending and
/// receiving allocate nothing.
pub struct Endpoint {
    socket: Socket,
    peer: Peer,
    address: String,
    /// A path this endpoint bound and removes when dropped.
    owned_path: Option<PathBuf>,
    buf: [u8; MAX_MESSAGE],
}

impl Endpoint {
    fn io<'a>(what: &'static str, address: &'a str) -> impl FnOnce(std::io::Error) -> TransportError + 'a {
        move |source| TransportError::Io {
            what,
            address: address.to_string(),
            source,
        }
    }

    fn new(socket: Socket, peer: Peer, address: String, owned_path: Option<PathBuf>) -> Endpoint {
        Endpoint {
            socket,
            peer,
            address,
            owned_path,
            buf: [0; MAX_MESSAGE],
        }
    }

    /// Binds `address` (the plant's side). A Unix socket's stale file at the path is replaced.
    pub fn bind(address: &EndpointAddress) -> Result<Endpoint, TransportError> {
        let name = address.to_string();
        match address {
            EndpointAddress::Unix(path) => {
                let _ = std::fs::remove_file(path);
                let s = UnixDatagram::bind(path).map_err(Endpoint::io("binding", &name))?;
                Ok(Endpoint::new(Socket::Unix(s), Peer::None, name, Some(path.clone())))
            }
            EndpointAddress::Udp(addr) => {
                let s = UdpSocket::bind(addr).map_err(Endpoint::io("binding", &name))?;
                let name = s.local_addr().map_or(name, |a| format!("udp:{a}"));
                Ok(Endpoint::new(Socket::Udp(s), Peer::None, name, None))
            }
        }
    }

    /// Connects to the plant at `address` (the host's side), from an address of its own: a
    /// Unix socket at the plant's path with `.host-PID` appended, or an ephemeral UDP port.
    pub fn connect(address: &EndpointAddress) -> Result<Endpoint, TransportError> {
        let name = address.to_string();
        match address {
            EndpointAddress::Unix(path) => {
                let mut own = path.clone().into_os_string();
                own.push(format!(".host-{}", std::process::id()));
                let own = PathBuf::from(own);
                let _ = std::fs::remove_file(&own);
                let s = UnixDatagram::bind(&own).map_err(Endpoint::io("binding the host's side of", &name))?;
                s.connect(path).map_err(Endpoint::io("connecting to", &name))?;
                Ok(Endpoint::new(Socket::Unix(s), Peer::Connected, name, Some(own)))
            }
            EndpointAddress::Udp(addr) => {
                let local: SocketAddr = if addr.is_ipv4() {
                    "0.0.0.0:0".parse().expect("an address")
                } else {
                    "[::]:0".parse().expect("an address")
                };
                let s = UdpSocket::bind(local).map_err(Endpoint::io("binding the host's side of", &name))?;
                s.connect(addr).map_err(Endpoint::io("connecting to", &name))?;
                Ok(Endpoint::new(Socket::Udp(s), Peer::Connected, name, None))
            }
        }
    }

    /// The endpoint's address as given (`unix:…`, `udp:…`; a bound UDP port as bound).
    pub fn address(&self) -> &str {
        &self.address
    }

    /// Sends `m` to the peer: the connected plant, or whoever wrote to this bound endpoint last.
    pub fn send(&mut self, m: &Message) -> Result<(), TransportError> {
        let n = m.encode(&mut self.buf).map_err(|source| TransportError::Message {
            address: self.address.clone(),
            source,
        })?;
        let bytes = &self.buf[..n];
        let io = Endpoint::io("sending to", &self.address);
        let sent = match (&self.socket, &self.peer) {
            (_, Peer::None) => return Err(TransportError::NoPeer(self.address.clone())),
            (Socket::Unix(s), Peer::Connected) => s.send(bytes),
            (Socket::Udp(s), Peer::Connected) => s.send(bytes),
            (Socket::Unix(s), Peer::Unix(p)) => s.send_to(bytes, p),
            (Socket::Udp(s), Peer::Udp(a)) => s.send_to(bytes, a),
            _ => unreachable!("a peer of the socket's own family"),
        };
        sent.map(|_| ()).map_err(io)
    }

    /// Waits for one message, at most `timeout` (`None`: without limit; the wait is
    /// `poll(2)`'s, to about the microsecond, not a socket timeout's kernel ticks); `Ok(None)`
    /// when the time passed with nothing. A bound endpoint's peer becomes the sender.
    pub fn recv(&mut self, timeout: Option<Duration>) -> Result<Option<Message>, TransportError> {
        if let Some(t) = timeout
            && !self.readable(t)?
        {
            return Ok(None);
        }
        let got = match &self.socket {
            Socket::Unix(s) => s.recv_from(&mut self.buf).map(|(n, from)| {
                if !matches!(self.peer, Peer::Connected)
                    && let Some(p) = from.as_pathname()
                {
                    self.peer = Peer::Unix(p.to_path_buf());
                }
                n
            }),
            Socket::Udp(s) => s.recv_from(&mut self.buf).map(|(n, from)| {
                if !matches!(self.peer, Peer::Connected) {
                    self.peer = Peer::Udp(from);
                }
                n
            }),
        };
        let n = got.map_err(Endpoint::io("receiving from", &self.address))?;
        Message::decode(&self.buf[..n])
            .map(Some)
            .map_err(|source| TransportError::Message {
                address: self.address.clone(),
                source,
            })
    }
}

impl Endpoint {
    /// Whether a datagram is waiting or arrives within `timeout`.
    fn readable(&self, timeout: Duration) -> Result<bool, TransportError> {
        let fd: RawFd = match &self.socket {
            Socket::Unix(s) => s.as_raw_fd(),
            Socket::Udp(s) => s.as_raw_fd(),
        };
        let deadline = std::time::Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            let mut pfd = libc::pollfd {
                fd,
                events: libc::POLLIN,
                revents: 0,
            };
            match poll(&mut pfd, left) {
                0 => return Ok(false),
                r if r > 0 => return Ok(true),
                _ => {
                    let e = std::io::Error::last_os_error();
                    if e.kind() != std::io::ErrorKind::Interrupted {
                        return Err(Endpoint::io("waiting on", &self.address)(e));
                    }
                }
            }
        }
    }
}

/// `ppoll(2)` on one descriptor for at most `left`, to the nanosecond.
#[cfg(any(target_os = "linux", target_os = "android"))]
fn poll(pfd: &mut libc::pollfd, left: Duration) -> libc::c_int {
    let ts = libc::timespec {
        tv_sec: left.as_secs().min(i32::MAX as u64) as libc::time_t,
        tv_nsec: left.subsec_nanos() as libc::c_long,
    };
    // SAFETY: `pfd` is one valid pollfd for a descriptor the caller owns and keeps open for
    // the call, `ts` a valid timespec; the null signal mask leaves the thread's as it is.
    unsafe { libc::ppoll(pfd, 1, &ts, std::ptr::null()) }
}

/// `poll(2)` on one descriptor for at most `left`, in whole milliseconds rounded up.
#[cfg(not(any(target_os = "linux", target_os = "android")))]
fn poll(pfd: &mut libc::pollfd, left: Duration) -> libc::c_int {
    let ms = left.as_micros().div_ceil(1000).min(i32::MAX as u128) as libc::c_int;
    // SAFETY: `pfd` is one valid pollfd for a descriptor the caller owns and keeps open for
    // the call.
    unsafe { libc::poll(pfd, 1, ms) }
}

impl Drop for Endpoint {
    fn drop(&mut self) {
        if let Some(p) = &self.owned_path {
            let _ = std::fs::remove_file(p);
        }
    }
}
