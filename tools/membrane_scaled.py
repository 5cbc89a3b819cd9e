#!/usr/bin/env python3
"""scenes/membrane_1m.toml scaled to a width of W nm (the same family of
scenes, for the linearity figures of validation/PERF.md): W/4 fibers per
family of W/2 nodes at 2 nm, i.e. W^2/4 nodes (W = 200: 10^4, 632: 99,856,
2000: 10^6, the shipped scene), the domain, seed slabs, boundary regions
and initial-velocity ramp scaled by W/2000 (the thickness, velocities and
physics are the scene's).

    python3 tools/membrane_scaled.py 632 > /tmp/m100k.toml
    target/release/perinet run /tmp/m100k.toml --out /tmp/m100k --steps 1000
"""
import os
import re
import sys

W = float(sys.argv[1])
scenes = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scenes")
text = open(os.path.join(scenes, "membrane_1m.toml")).read()
text = text.replace(
    'extends = "test1_stretch_vdw.toml"',
    'extends = "%s"' % os.path.abspath(os.path.join(scenes, "test1_stretch_vdw.toml")),
)
text = text.replace("count = 500", "count = %d" % int(W / 4))
text = text.replace("nodes_per_fiber = 1000", "nodes_per_fiber = %d" % int(W / 2))
scale = W / 2000.0
head, body = text.split("\ndomain =", 1)
# In-plane coordinates (|v| >= 100 nm) scale; the thickness (|z| <= 3) does not.
body = re.sub(
    r"-?\d+\.\d+",
    lambda m: repr(float(m.group(0)) * scale) if abs(float(m.group(0))) >= 100 else m.group(0),
    body,
)
# The seed slabs stay 5 nm thick: [-W/2, -W/2 + 5].
body = body.replace(repr(-995.0 * scale), repr(-W / 2 + 5))
print(head + "\ndomain =" + body, end="")
