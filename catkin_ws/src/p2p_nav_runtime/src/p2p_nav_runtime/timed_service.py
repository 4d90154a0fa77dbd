"""A ROS service call that gives up after a timeout (rospy's calls cannot time out)."""
import concurrent.futures
import select

import rospy


class ServiceFailed(Exception):
    """The call failed or timed out; the message says which and why."""


class TimedService:
    """A persistent service proxy whose calls give up after ``timeout_s``.

    rospy calls cannot time out by themselves. Connecting (a lookup at the master, then a
    TCP connection) runs in a worker thread that the caller abandons after the timeout, as
    a master that accepts connections and never answers would otherwise hang the caller.
    Once connected, calls run in the caller's thread on the kept connection: the request
    is sent, ``select`` waits up to the timeout for the answer, and rospy reads it. The
    control loop calls two services every cycle, and the hop to a worker and back doubled
    each call (0.18 to 0.35 ms at p50, 0.7 to 1.7 ms at p99, measured on the sim graph).
    rospy's own call cannot be used for this: its receive loop retries a socket timeout
    for ever. The direct call uses the persistent proxy's transport (``send_message``,
    ``receive_once``, as ``ServiceProxy.call`` does). After a timeout or an error the
    connection is closed and re-opened on the next call.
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
        try:
            proxy.seq += 1
            transport.send_message(req, proxy.seq)
            ready, _, _ = select.select([transport.socket], [], [], self.timeout_s)
            if not ready:
                self._drop()
                raise ServiceFailed(f'{self.name}: no answer within {self.timeout_s:g} s')
            responses = transport.receive_once()
        except (rospy.ServiceException, rospy.ROSException, OSError, ValueError) as e:
            # ValueError: select on a socket closed under it (close() from another thread)
            self._drop()
            raise ServiceFailed(f'{self.name}: {e}') from None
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
