import os; os.environ.setdefault('OMP_NUM_THREADS','1')
import time, numpy as np
from crossmodal_ros.core.predicted_objects import build_predicted_objects, predicted_objects_cdr
from crossmodal_ros.core.overlay import render_overlay, encode_jpeg
from crossmodal_ros.core.camera import PinholeCamera, camera_extrinsics
from crossmodal_ros.core.types import Predictions, TrackedObjects
from crossmodal_ros.core.modes import select_modes
rng=np.random.default_rng(0)
A=32
tracks=TrackedObjects(stamp_ns=5, frame_id="odom", track_ids=np.arange(A), class_ids=np.zeros(A,int), xy_m=rng.normal(size=(A,2))*20,
  z_m=np.zeros(A), yaw_rad=rng.uniform(-3,3,A), extent_m=np.ones((A,3)), velocity_mps=rng.normal(size=(A,2)))
samples=(tracks.xy_m[:,None,None,:]+np.cumsum(rng.normal(size=(A,20,10,2)),axis=2)).astype(np.float32)
m=select_modes(samples,6)
pred=Predictions(stamp_ns=5, frame_id="odom", track_ids=tracks.track_ids, class_ids=tracks.class_ids, trajectories=m.trajectories,
  scores=m.probabilities, probabilities=m.probabilities, branch="lidar", backend="x", current_xy=tracks.xy_m.astype(np.float32))
def t(f, n=100):
    f(); t0=time.process_time()
    for _ in range(n): f()
    return (time.process_time()-t0)/n*1e3
print("modes %.2f ms" % t(lambda: select_modes(samples,6), 300))
print("build+cdr %.2f ms" % t(lambda: predicted_objects_cdr(build_predicted_objects(pred, tracks))))
d=build_predicted_objects(pred, tracks)
print("cdr %.2f ms" % t(lambda: predicted_objects_cdr(d)))
cam=PinholeCamera(K=np.array([[360.8,0,304.8],[0,360.8,86.5],[0,0,1]]), width=621, height=188, T_ego_from_camera=camera_extrinsics((1.6,0,1.5),(0,0,0)))
img=np.zeros((188,621,3),np.uint8)
print("overlay %.2f ms" % t(lambda: render_overlay(img, pred, cam, np.eye(3)), 50))
o=render_overlay(img, pred, cam, np.eye(3))
print("jpeg %.2f ms" % t(lambda: encode_jpeg(o), 50))
