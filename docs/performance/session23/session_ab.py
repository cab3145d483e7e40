"""This session's two changes together against session 22's behaviour, in alternate whole bench cycles of one
process (32 agents, N = 20, 100 000-point sweeps; engine cycle + markers + PredictedObjects, without the
intake): session 22 = PredictedObjects from 9a72054's module and the BEV flow after the static raster;
session 23 = this tree. Argument: passes over the recording (default 3).

    python docs/performance/session23/session_ab.py 3
"""
import alternate_cycles as A

from crossmodal_ros.core import inputs as I
from crossmodal_ros.core import predicted_objects as NEW
from crossmodal_ros.core.markers import line_strips

OLD = A.session22_module("crossmodal_ros/core/predicted_objects.py")
pred, inputs = A.shipped_predictor()
messages = A.bench_messages()
real_beside = I.beside
state = {"s23": True}
I.beside = lambda main, side: real_beside(main, side) if state["s23"] else (main(), side())


def publish(engine, result, mode):
    line_strips(result.predictions, 6, 0.3)
    M = NEW if mode == "session 23" else OLD
    got = M.cycle_tracks(engine.pipeline, result.predictions)
    if got is not None:
        M.predicted_objects_cdr(M.build_predicted_objects(result.predictions, got[0], T_out_from_tracks=got[1]))


times = A.alternate(pred, inputs, messages, ("session 23", "session 22"),
                    lambda mode: state.update(s23=mode == "session 23"), A.passes_argument(), publish)
for mode in ("session 22", "session 23"):
    print(A.summary(mode, times[mode]))
