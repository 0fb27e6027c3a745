"""ctypes bindings to rcl's ``rcl_take_serialized_message``, which gives a sample's publisher.

rclpy 7.1 (Jazzy) does not hand a subscription callback the publisher GID that rcl's
``rmw_message_info_t`` carries; :class:`.guarded.GuardedSubscription` takes its samples through
these bindings instead, from the librcl and librcutils this process's rclpy loaded.

The ABI assumed (ROS 2 Jazzy: rcl 9, rmw 7, rcutils 6; x86-64 and aarch64 Linux):

- ``rmw_message_info_t``: int64 source_timestamp, int64 received_timestamp, uint64
  publication_sequence_number, uint64 reception_sequence_number, rmw_gid_t publisher_gid,
  bool from_intra_process; ``rmw_gid_t``: const char * implementation_identifier, uint8
  data[RMW_GID_STORAGE_SIZE = 16];
- ``rcl_serialized_message_t`` = ``rcutils_uint8_array_t``: uint8 * buffer, size_t
  buffer_length, size_t buffer_capacity, rcutils_allocator_t allocator (five pointers:
  allocate, deallocate, reallocate, zero_allocate, state);
- ``rcl_ret_t rcl_take_serialized_message(const rcl_subscription_t *, rcl_serialized_message_t
  *, rmw_message_info_t *, rmw_subscription_allocation_t *)``, RCL_RET_OK = 0;
  ``rcutils_uint8_array_init(array *, size_t capacity, const rcutils_allocator_t *)``,
  ``rcutils_uint8_array_fini(array *)``, ``rcutils_get_default_allocator()`` by value.

- ``rcl_subscription_content_filter_options_t`` = ``rmw_subscription_content_filter_options_t``:
  char * filter_expression, rcutils_string_array_t expression_parameters (size_t size,
  char ** data, rcutils_allocator_t allocator); ``rcl_subscription_content_filter_options_init
  (const rcl_subscription_t *, const char * expression, size_t argc, const char * argv[],
  options *)``, ``rcl_subscription_set_content_filter(const rcl_subscription_t *, const
  options *)``, ``rcl_subscription_content_filter_options_fini(const rcl_subscription_t *,
  options *)``, ``bool rcl_subscription_is_cft_enabled(const rcl_subscription_t *)``.

A distribution whose layouts differ needs these structures changed with it
(tests/ros/test_guarded.py checks the GIDs against the graph's).
"""

from __future__ import annotations

import ctypes

RCL_RET_OK = 0
RMW_GID_STORAGE_SIZE = 16  # rmw/types.h (Jazzy)


class Gid(ctypes.Structure):
    _fields_ = [
        ("implementation_identifier", ctypes.c_char_p),
        ("data", ctypes.c_uint8 * RMW_GID_STORAGE_SIZE),
    ]


class MessageInfo(ctypes.Structure):  # rmw_message_info_t
    _fields_ = [
        ("source_timestamp", ctypes.c_int64),
        ("received_timestamp", ctypes.c_int64),
        ("publication_sequence_number", ctypes.c_uint64),
        ("reception_sequence_number", ctypes.c_uint64),
        ("publisher_gid", Gid),
        ("from_intra_process", ctypes.c_bool),
    ]


class Allocator(ctypes.Structure):  # rcutils_allocator_t
    _fields_ = [
        ("allocate", ctypes.c_void_p),
        ("deallocate", ctypes.c_void_p),
        ("reallocate", ctypes.c_void_p),
        ("zero_allocate", ctypes.c_void_p),
        ("state", ctypes.c_void_p),
    ]


class SerializedMessage(ctypes.Structure):  # rcutils_uint8_array_t = rcl_serialized_message_t
    _fields_ = [
        ("buffer", ctypes.POINTER(ctypes.c_uint8)),
        ("buffer_length", ctypes.c_size_t),
        ("buffer_capacity", ctypes.c_size_t),
        ("allocator", Allocator),
    ]


class StringArray(ctypes.Structure):  # rcutils_string_array_t
    _fields_ = [
        ("size", ctypes.c_size_t),
        ("data", ctypes.c_void_p),
        ("allocator", Allocator),
    ]


class ContentFilterOptions(ctypes.Structure):  # rcl_subscription_content_filter_options_t
    _fields_ = [
        ("filter_expression", ctypes.c_char_p),
        ("expression_parameters", StringArray),
    ]


_libs: tuple | None = None


def libraries():
    """librcl and librcutils (those this process's rclpy loaded), their signatures set."""
    global _libs
    if _libs is None:
        rcl, rcutils = ctypes.CDLL("librcl.so"), ctypes.CDLL("librcutils.so")
        rcutils.rcutils_get_default_allocator.restype = Allocator
        rcutils.rcutils_uint8_array_init.argtypes = [
            ctypes.POINTER(SerializedMessage),
            ctypes.c_size_t,
            ctypes.POINTER(Allocator),
        ]
        rcutils.rcutils_uint8_array_fini.argtypes = [ctypes.POINTER(SerializedMessage)]
        rcl.rcl_take_serialized_message.argtypes = [
            ctypes.c_void_p,
            ctypes.POINTER(SerializedMessage),
            ctypes.POINTER(MessageInfo),
            ctypes.c_void_p,
        ]
        options = ctypes.POINTER(ContentFilterOptions)
        rcl.rcl_subscription_content_filter_options_init.argtypes = [
            ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t, ctypes.c_void_p, options]
        rcl.rcl_subscription_set_content_filter.argtypes = [ctypes.c_void_p, options]
        rcl.rcl_subscription_content_filter_options_fini.argtypes = [ctypes.c_void_p, options]
        rcl.rcl_subscription_is_cft_enabled.argtypes = [ctypes.c_void_p]
        rcl.rcl_subscription_is_cft_enabled.restype = ctypes.c_bool
        _libs = rcl, rcutils
    return _libs


def set_content_filter(subscription: int, expression: str) -> bool:
    """Have DDS deliver to rcl subscription ``subscription`` (its address) only the samples
    that match ``expression`` (the WHERE part of a DDS SQL query on the message's fields, e.g.
    ``"state <> 0"``): the others never wake the process.

    Returns:
        Whether the middleware filters (content-filtered topics enabled); False: every sample
        is still delivered, and the subscriber must check them itself.
    """
    rcl, rcutils = libraries()
    options = ContentFilterOptions()
    ok = rcl.rcl_subscription_content_filter_options_init(
        subscription, expression.encode(), 0, None, ctypes.byref(options)) == RCL_RET_OK
    if ok:
        ok = rcl.rcl_subscription_set_content_filter(
            subscription, ctypes.byref(options)) == RCL_RET_OK
        rcl.rcl_subscription_content_filter_options_fini(subscription, ctypes.byref(options))
    if not ok:
        rcutils.rcutils_reset_error()  # rcl's error state, so that the next call starts clean
    return ok and bool(rcl.rcl_subscription_is_cft_enabled(subscription))


def info_dict(info: MessageInfo) -> dict:
    """The fields of ``info`` rclpy's own message info dict has (the GID is not among them)."""
    return {
        "source_timestamp": info.source_timestamp,
        "received_timestamp": info.received_timestamp,
        "publication_sequence_number": info.publication_sequence_number,
        "reception_sequence_number": info.reception_sequence_number,
    }
