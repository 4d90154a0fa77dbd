"""A ROS service call that gives up after a timeout (rospy's calls cannot time out)."""
import concurrent.futures

import rospy


class ServiceFailed(Exception):
    """The call failed or timed out; the message says which and why."""


class TimedService:
    """A persistent service proxy whose calls give up after ``timeout_s``.

    rospy calls cannot time out by themselves; the call runs in a worker thread. After a
    timeout or an error the connection is closed and re-opened on the next call.
    """

    def __init__(self, name, srv_type, timeout_s):
        self.name, self.srv_type, self.timeout_s = name, srv_type, timeout_s
        self._proxy = None
        self._closed = False
        self._pool = concurrent.futures.ThreadPoolExecutor(max_workers=1)

    def call(self, req):
        """The service's response to ``req``; ServiceFailed on an error, a timeout, or
        after :meth:`close`."""
        if self._closed:
            raise ServiceFailed(f'{self.name}: closed')
        if self._proxy is None:
            self._proxy = rospy.ServiceProxy(self.name, self.srv_type, persistent=True)
        future = self._pool.submit(self._proxy.call, req)
        try:
            return future.result(timeout=self.timeout_s)
        except concurrent.futures.TimeoutError:
            self._drop(abandon_worker=True)
            raise ServiceFailed(f'{self.name}: no answer within {self.timeout_s:g} s') from None
        except (rospy.ServiceException, rospy.ROSException, OSError) as e:
            self._drop()
            raise ServiceFailed(f'{self.name}: {e}') from None

    def _drop(self, abandon_worker=False):
        proxy, self._proxy = self._proxy, None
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
