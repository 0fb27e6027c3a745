"""A message's CDR bytes with every alignment gap zero: comparable byte for byte.

``rclpy.serialization.serialize_message`` serialises into a buffer fresh from ``malloc``, and
Fast CDR skips the alignment gaps (after a string or a bool, before an 8-byte number) without
writing them: those bytes are whatever the heap held there before, so two serialisations of
equal messages may differ in them (tests/ros/test_reused_messages.py shows it). :func:`cdr`
calls the same ``rmw_serialize`` on the same C message, into a buffer zeroed first and as large
as rmw's estimate, so that it is not reallocated: every other byte is what the serialiser wrote,
the gaps are zero. Two messages give equal :func:`cdr` bytes exactly when their fields
serialise alike (a -0.0 where the other has 0.0 differs; ``==`` on the messages says equal).

The C side (rosidl_generator_py, rmw 7): the message class's type support capsules
``_CREATE_ROS_MESSAGE`` ``void *()``, ``_CONVERT_FROM_PY`` ``bool(PyObject *, void *)``,
``_DESTROY_ROS_MESSAGE`` ``void(void *)``, ``_TYPE_SUPPORT`` ``rosidl_message_type_support_t *``;
``rmw_ret_t rmw_serialize(const void *, const rosidl_message_type_support_t *,
rmw_serialized_message_t *)`` with RMW_RET_OK 0; the buffer is uav_mpc_ros.rcl_take's.
"""

from __future__ import annotations

import ctypes

from rclpy.serialization import serialize_message
from rclpy.type_support import check_for_type_support

from uav_mpc_ros.rcl_take import RCL_RET_OK, SerializedMessage, libraries

_capsule = ctypes.pythonapi.PyCapsule_GetPointer
_capsule.restype, _capsule.argtypes = ctypes.c_void_p, [ctypes.py_object, ctypes.c_char_p]
_rmw_serialize = libraries()[0].rmw_serialize  # the rmw librcl links (its dependency)
_rmw_serialize.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(SerializedMessage)]


def _function(cls, name: str, prototype):
    return prototype(_capsule(getattr(cls, name), None))


def cdr(msg) -> bytes:
    """``msg`` serialised by ``rmw_serialize`` as ``serialize_message`` does, gaps zero."""
    cls = type(msg)
    check_for_type_support(cls)
    create = _function(cls, "_CREATE_ROS_MESSAGE", ctypes.CFUNCTYPE(ctypes.c_void_p))
    convert = _function(cls, "_CONVERT_FROM_PY",
                        ctypes.PYFUNCTYPE(ctypes.c_bool, ctypes.py_object, ctypes.c_void_p))
    destroy = _function(cls, "_DESTROY_ROS_MESSAGE", ctypes.CFUNCTYPE(None, ctypes.c_void_p))
    capacity = len(serialize_message(msg))  # rmw's estimate: resized to it otherwise
    _, rcutils = libraries()
    buffer = SerializedMessage()
    if rcutils.rcutils_uint8_array_init(ctypes.byref(buffer), capacity, ctypes.byref(
            rcutils.rcutils_get_default_allocator())) != RCL_RET_OK:
        raise MemoryError("cannot allocate the serialisation buffer")
    c_msg = create()
    try:
        ctypes.memset(buffer.buffer, 0, capacity)
        zeroed = ctypes.addressof(buffer.buffer.contents)
        if not convert(msg, c_msg):
            raise ValueError(f"cannot convert the {cls.__name__} to its C message")
        ret = _rmw_serialize(c_msg, _capsule(cls._TYPE_SUPPORT, None), ctypes.byref(buffer))
        if ret != RCL_RET_OK or ctypes.addressof(buffer.buffer.contents) != zeroed:
            raise RuntimeError(f"rmw_serialize returned {ret} or serialised into another buffer")
        return ctypes.string_at(buffer.buffer, buffer.buffer_length)
    finally:
        destroy(c_msg)
        rcutils.rcutils_uint8_array_fini(ctypes.byref(buffer))
