//! The control service's iceoryx2 ports (its one server slot and the event clients signal after
//! each request) and which of its clients' nodes are alive.

use std::time::Duration;

use iceoryx2::identifiers::{UniqueClientId, UniqueNodeId};
use iceoryx2::port::listener::ListenerWaitError;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::server::ServerCreateError;
use iceoryx2::service::port_factory::PortFactory;
use tracing::{info, warn};

use crate::pool::{self, SessionService};
use crate::{DaemonError, CONTROL_WAKE_PERIOD};

/// The control service's server port.
pub(crate) type ControlServer = iceoryx2::port::server::Server<ipc::Service, [u8], (), [u8], ()>;
/// The control service.
pub(crate) type ControlService = iceoryx2::service::port_factory::request_response::PortFactory<
    ipc::Service,
    [u8],
    (),
    [u8],
    (),
>;

/// The control thread's iceoryx2 node and ports: the control service's one server slot, and the
/// event clients signal after each request.
pub(crate) struct ControlPorts {
    node: Node<ipc::Service>,
    pub(crate) service: ControlService,
    pub(crate) server: ControlServer,
    wake: iceoryx2::port::listener::Listener<ipc::Service>,
}

impl ControlPorts {
    /// Claims `{prefix}/control`. A daemon killed with SIGKILL left its ports behind: they are
    /// removed first. The service has room for one server, so a second daemon cannot join in.
    pub(crate) fn claim(prefix: &str) -> Result<Self, DaemonError> {
        let node = NodeBuilder::new()
            .config(rangedik_client::load_ipc_config())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .map_err(|e| ipc("node", e))?;
        let name = format!("{prefix}/control");
        let name: ServiceName = name
            .as_str()
            .try_into()
            .map_err(|e| ipc("service name", format!("{name}: {e:?}")))?;
        let cleanup = |timeout| cleanup_dead_nodes(&node, Some(timeout));
        cleanup(Duration::from_millis(500));
        let control = node
            .service_builder(&name)
            .request_response::<[u8], [u8]>()
            .max_clients(32)
            .max_servers(1)
            .max_nodes(64)
            .open_or_create()
            .map_err(|e| ipc("control service", e))?;
        let create_server = || {
            control
                .server_builder()
                .initial_max_slice_len(4096)
                .allocation_strategy(AllocationStrategy::PowerOfTwo)
                .create()
        };
        let server = match create_server() {
            // A dead daemon's slot another process was still cleaning: wait for it once more.
            Err(ServerCreateError::ExceedsMaxSupportedServers) => {
                cleanup(Duration::from_secs(2));
                create_server()
            }
            other => other,
        };
        let already = || DaemonError::AlreadyServing(prefix.to_owned());
        let server = server.map_err(|e| match e {
            ServerCreateError::ExceedsMaxSupportedServers => already(),
            e => ipc("control server", e),
        })?;
        // A control service created by an older daemon may have room for more servers.
        if control.dynamic_config().number_of_servers() > 1 {
            return Err(already());
        }
        // Clients signal each control request on this event, so the control thread can block
        // between requests instead of polling on the cores the session workers spin on.
        let wake = node
            .service_builder(&name)
            .event()
            .max_notifiers(64)
            .max_nodes(64)
            .open_or_create()
            .map_err(|e| ipc("control event service", e))?
            .listener_builder()
            .create()
            .map_err(|e| ipc("control listener", e))?;
        Ok(Self {
            node,
            service: control,
            server,
            wake,
        })
    }

    /// Removes the resources of dead processes (waiting up to `timeout` for another process's
    /// cleanup, or not at all); how many it cleaned up.
    pub(crate) fn cleanup_dead_nodes(&self, timeout: Option<Duration>) -> usize {
        cleanup_dead_nodes(&self.node, timeout)
    }

    /// Sleeps until a client signals a request. The timeout bounds how late shutdown, the
    /// periodic cleanup and a client that does not signal are seen.
    pub(crate) fn wait_for_request(&self) {
        match self.wake.timed_wait(|_| {}, CONTROL_WAKE_PERIOD) {
            // SIGINT/SIGTERM interrupt the wait: the loop then sees the shutdown flag.
            Ok(_) | Err(ListenerWaitError::InterruptSignal) => {}
            Err(e) => {
                warn!(error = %e, "control wait failed");
                std::thread::sleep(CONTROL_WAKE_PERIOD);
            }
        }
    }
}

fn cleanup_dead_nodes(node: &Node<ipc::Service>, timeout: Option<Duration>) -> usize {
    let cleaned = match timeout {
        Some(t) => node.blocking_cleanup_dead_nodes(t),
        None => node.try_cleanup_dead_nodes(),
    };
    if cleaned.cleanups > 0 {
        info!(
            cleanups = cleaned.cleanups,
            "removed the resources of dead processes"
        );
    }
    cleaned.cleanups as usize
}

/// The nodes on `service`'s node list that iceoryx2 does not know to be dead (in a state other
/// than dead; a node whose state cannot be read, for permissions or half made, counts as alive);
/// `None` if the list cannot be read.
pub(crate) fn live_nodes<F: PortFactory>(service: &F) -> Option<Vec<UniqueNodeId>> {
    use iceoryx2::node::{NodeState, NodeView};
    let mut alive = Vec::with_capacity(2 * pool::SESSION_CLIENTS);
    let listed = service.nodes(|state| {
        match state {
            NodeState::Alive(node) => alive.push(*node.id()),
            NodeState::Dead(_) => {}
            NodeState::Inaccessible(id) | NodeState::Undefined(id) => alive.push(id),
        }
        CallbackProgression::Continue
    });
    listed.ok().map(|()| alive)
}

/// The clients on `service` whose node is alive ([`live_nodes`]); all of them, if the node list
/// cannot be read.
pub(crate) fn live_clients(service: &SessionService) -> usize {
    let Some(alive) = live_nodes(service) else {
        return service.dynamic_config().number_of_clients();
    };
    let mut clients = 0;
    service.dynamic_config().list_clients(|client| {
        clients += usize::from(alive.contains(&client.node_id));
        CallbackProgression::Continue
    });
    clients
}

/// The node of the control client `origin`, if it is still on the control service.
pub(crate) fn client_node(
    service: &ControlService,
    origin: UniqueClientId,
) -> Option<UniqueNodeId> {
    let mut node = None;
    service.dynamic_config().list_clients(|client| {
        if client.client_id == origin {
            node = Some(client.node_id);
            return CallbackProgression::Stop;
        }
        CallbackProgression::Continue
    });
    node
}

fn ipc(what: &'static str, e: impl std::fmt::Display) -> DaemonError {
    DaemonError::Ipc {
        what,
        message: e.to_string(),
    }
}
