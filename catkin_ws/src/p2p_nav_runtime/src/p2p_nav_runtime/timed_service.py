"""A ROS service call that gives up after a timeout (rospy's calls cannot time out)."""
import concurrent.futures
import select

import rospy


# what a direct call on the kept connection can raise: rospy's transport errors
# (TransportTerminated, TransportException: ROSInternalException), the server handler's
# ServiceException, socket errors, and None attributes of a transport closed meanwhile
_TRANSPORT_ERRORS = (rospy.ServiceException, rospy.ROSException,
                     rospy.exceptions.ROSInternalException, OSError, AttributeError,
                     TypeError, ValueError)


class ServiceFailed(Exception):
    """The call failed or timed out; the message says which and why."""


class TimedService:
    """A persistent service proxy whose calls give up after ``timeout_s``.

    rospy calls cannot time out by themselves. Connecting (a lookup at the master, then a
    TCP connection) runs in a worker thread that the caller abandons after the timeout, as
    a master that accepts connections and never answers would otherwise hang the caller.
    Once connected, calls run in the caller's thread on the kept connection: the request
    is sent, ``poll`` waits up to the timeout for the answer, and rospy reads it. The
    control loop calls two services every cycle, and the hop to a worker and back doubled
    each call (0.18 to 0.35 ms at p50, 0.7 to 1.7 ms at p99, measured on the sim graph).
    rospy's own call cannot be used for this: its receive loop retries a socket timeout
    for ever. The direct call uses the persistent proxy's transport (``send_message``,
    ``receive_once``, as ``ServiceProxy.call`` does; its transport errors are caught as
    that converts them). Once the answer has begun to arrive, rospy reads the rest without
    a timeout: an answer of some 40 bytes arrives whole on a local or LAN link. After a
    timeout or an error the connection is closed and re-opened on the next call (an answer
    that comes after its timeout would otherwise be read as the next call's: a rospy
    service answer carries no sequence number).
    """

    def __init__(self, name, srv_type, timeout_s):
        self.name, self.srv_type, self.timeout_s = name, srv_type, timeout_s
        self._proxy = None
        self._connected = False
        self._closed = False
        self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=1)

    def call(self, req):
        """The service's response to ``req``; ServiceFailed on an error, a timeout, or
        after :meth:`close`."""
        if self._closed:
            raise ServiceFailed(f'{self.name}: closed')
        if self._proxy is None:
            self._proxy = rospy.ServiceProxy(self.name, self.srv_type, persistent=True)
            self._connected = False
        if self._connected:
            return self._call_direct(req)
        future = self._pool.submit(self._proxy.call, req)
        try:
            response = future.result(timeout=self.timeout_s)
        except concurrent.futures.TimeoutError:
            self._drop(abandon_worker=True)
            raise ServiceFailed(f'{self.name}: no answer within {self.timeout_s:g} s') from None
        except (rospy.ServiceException, rospy.ROSException, OSError) as e:
            self._drop()
            raise ServiceFailed(f'{self.name}: {e}') from None
        self._connected = self._kept_connection()
        return response

    def _call_direct(self, req):
        proxy = self._proxy
        transport = proxy.transport
        if not isinstance(req, proxy.request_class):
            raise TypeError(f'{self.name}: a {type(req).__name__} is not a '
                            f'{proxy.request_class.__name__}')
        if transport is None or transport.socket is None or transport.done:
            self._drop()                        # closed under us: connect afresh
            return self.call(req)
        try:
            proxy.seq += 1
            transport.send_message(req, proxy.seq)
            poller = select.poll()
            poller.register(transport.socket, select.POLLIN | select.POLLPRI)
            if not poller.poll(self.timeout_s * 1000.0):
                self._drop()
                raise ServiceFailed(f'{self.name}: no answer within {self.timeout_s:g} s')
            responses = transport.receive_once()
        except _TRANSPORT_ERRORS as e:
            # rospy's transport raises its own exceptions (TransportTerminated on a closed
            # peer: the server restarted), which ServiceProxy.call converts; and a close()
            # from another thread leaves None where the socket was
            self._drop()
            raise ServiceFailed(f'{self.name}: {type(e).__name__}: {e}') from None
        if len(responses) != 1:
            self._drop()
            raise ServiceFailed(f'{self.name}: {len(responses)} responses to one request')
        return responses[0]

    def _kept_connection(self):
        """True when the proxy keeps a connection that later calls can use directly."""
        transport = getattr(self._proxy, 'transport', None)
        return getattr(transport, 'socket', None) is not None

    def _drop(self, abandon_worker=False):
        proxy, self._proxy = self._proxy, None
        self._connected = False
        if abandon_worker:
            # the stuck call keeps its thread until its socket closes; start a fresh one
            self._pool.shutdown(wait=False)
            self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=1)
        if proxy is not None:
            try:
                proxy.close()
            except (OSError, rospy.ROSException):
                pass

    def close(self):
        """Close the connection; later calls fail with ServiceFailed."""
        self._closed = True
        self._drop()
        self._pool.shutdown(wait=False)
