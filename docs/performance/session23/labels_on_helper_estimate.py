"""Whole bench cycles, alternating in one process: A as shipped; B an estimate of moving the label projection to
the helper thread: the helper projects the labels after the BEV flow, and the cycle thread renders the static
raster without labels (the label scatter, about 0.2 ms, is left out, so B is a bound).

    python docs/performance/session23/labels_on_helper_estimate.py 3
"""
import alternate_cycles as A
import numpy as np

from crossmodal_ros.core import bev as B
from crossmodal_ros.core import inputs as I

pred, inputs = A.shipped_predictor()
messages = A.bench_messages()
state = {"mode": "A", "window": None}
real_labels = B.point_labels_from_camera
# B renders without labels on the cycle thread
I.point_labels_from_camera = lambda points, camera, image: None if state["mode"] == "B" else real_labels(points, camera,
                                                                                                          image)
real_beside = I.beside


def beside(main, side):
    if state["mode"] != "B":
        return real_beside(main, side)
    w = state["window"]

    def flow_then_labels():
        flow = side()
        points = B.lidar_points_in_window(w.clouds[0].points_in_lidar, np.asarray(w.T_ego_from_lidar), np.zeros(3))
        real_labels(points, w.camera, w.labels[0].pixels)
        return flow
    return real_beside(main, flow_then_labels)


I.beside = beside
step = pred.step


def remember_window(window, branch):
    state["window"] = window
    return step(window, branch)


pred.step = remember_window
times = A.alternate(pred, inputs, messages, ("A", "B"), lambda mode: state.update(mode=mode), A.passes_argument())
for mode in ("A", "B"):
    print(A.summary(mode, times[mode]))
