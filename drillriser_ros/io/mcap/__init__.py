"""MCAP recordings of the twin (``ros2`` profile), one module per concern.

* :mod:`.schemas`: ``ros2msg`` schema texts of the message types (no ROS imports);
* :mod:`.cdr`: exact, zero-padded CDR encoding of messages, vectorised for packed arrays;
* :mod:`.qos`: the ``offered_qos_profiles`` text rosbag2 writes and reads;
* :mod:`.log`: the crash-tolerant, never-blocking recorder (:class:`~.log.McapLogger`);
* :mod:`.read`: robust linear reading, also of files whose writer was killed;
* :mod:`.recovery`: ``mcap-info``'s summary and a valid copy of what can still be read.

Topic names, types and QoS of the twin come from :mod:`drillriser_ros.interface`; nothing here
imports :mod:`drillriser_ros.ros`.
"""
