"""The HPA test rig behind UDP (ROS-free).

* :mod:`hpa_udp.protocol`: the fixed-size binary datagrams (magic, version, type, session,
  sequence number, CRC32) and the ordering/loss accounting, documented byte for byte.
* :mod:`hpa_udp.adapter`: :class:`~hpa_udp.adapter.UdpAdapter`, a
  :class:`hpa_core.hardware.HardwarePort` that reaches a rig through the protocol.
* :mod:`hpa_udp.rig`: ``hpa-udp-rig``, :class:`hpa_core.sim_rig.SimulatedRig` behind the
  protocol in a process of its own (:class:`~hpa_udp.rig.RigServer`).
* :mod:`hpa_udp.host`: ``hpa-udp-host``, a tiny host running the scenario's control loop
  through the adapter and comparing the run with ``simulate()``.
"""
