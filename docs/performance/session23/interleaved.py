"""Whole bench cycles (32 agents, N = 20, 100 000-point sweeps; engine cycle + markers + PredictedObjects,
without the intake) with the BEV flow drawn beside the static raster in every other cycle and in order in
the others, in one process, so that the machine's drift falls on both alike. Argument: passes over the
recording (default 3).

    python docs/performance/session23/interleaved.py 3
"""
import alternate_cycles as A

from crossmodal_ros.core import inputs as I

pred, inputs = A.shipped_predictor()
messages = A.bench_messages()
real_beside = I.beside
state = {"beside": True}
I.beside = lambda main, side: real_beside(main, side) if state["beside"] else (main(), side())
times = A.alternate(pred, inputs, messages, ("beside", "in order"), lambda mode: state.update(beside=mode == "beside"),
                    A.passes_argument())
for mode in ("in order", "beside"):
    print(A.summary(f"flow {mode}", times[mode]))
