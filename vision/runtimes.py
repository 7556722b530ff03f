"""The exported backbone (see :mod:`vision.onnx_export`) run by ONNX Runtime or OpenVINO.

Each runtime is a callable from a (B, S, S, 3) uint8 batch to (B, D) float32 features that
may be called from several threads at once, one batch per call on one core each: the
extractor runs ``threads`` batches side by side, as it does with torch (small batches of
this network leave intra-op threads waiting on each other). Measured here (2-core Xeon,
shared, 60 images, interleaved runs, fastest of 7): torch float32 1.27 s; ONNX Runtime
0.71 s as 2 single-thread calls side by side, against 0.80 s for one call at a time on 2
intra-op threads and 1.18 s for all 60 at once; OpenVINO 0.43 s with 2 streams and a
request per call, against 0.68 s for its latency mode on all 60 at once.

Both packages are imported only when their runtime is built.
"""

from __future__ import annotations

import queue
import sys
import threading

import numpy as np

__all__ = ["OnnxRuntimeBackbone", "OpenVinoBackbone", "build_runtime"]


class OnnxRuntimeBackbone:
    """One ONNX Runtime session of one thread per call; calls from several threads run side by side."""

    name = "onnxruntime"

    def __init__(self, model: bytes):
        import onnxruntime as ort

        options = ort.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
        # Threads that spin while waiting collapse when the cores are shared (see vision._torch).
        options.add_session_config_entry("session.intra_op.allow_spinning", "0")
        options.log_severity_level = 3  # errors only: its notes on unused initialisers are noise
        self._session = ort.InferenceSession(model, options, providers=["CPUExecutionProvider"])
        self._input = self._session.get_inputs()[0].name

    def __call__(self, images: np.ndarray) -> np.ndarray:
        return self._session.run(None, {self._input: np.ascontiguousarray(images)})[0]


class OpenVinoBackbone:
    """An OpenVINO CPU model compiled for ``streams`` parallel requests, lent one per call.

    The requests are made once, here, and handed out by a queue: a call waits for an idle
    one, so any number of threads may call and at most ``streams`` run at a time. Only the
    waiting for a result runs outside :attr:`_binding`, a lock on OpenVINO's Python
    bindings: two workers copying their batches in through ``InferRequest.infer`` at once
    deadlocked here (both stuck in its input copy, under load). Float32 inference is asked
    for explicitly: on CPUs with native bfloat16 OpenVINO would otherwise run bfloat16 by
    default (measured here: min cosine 0.990 to float32, too far).
    """

    name = "openvino"

    def __init__(self, model: bytes, streams: int):
        ov = _openvino()
        core = ov.Core()
        compiled = core.compile_model(core.read_model(model), "CPU", {
            "PERFORMANCE_HINT": "THROUGHPUT", "NUM_STREAMS": streams, "INFERENCE_NUM_THREADS": streams,
            "INFERENCE_PRECISION_HINT": "f32"})
        self._tensor = ov.Tensor
        self._binding = threading.Lock()
        self._idle: queue.SimpleQueue = queue.SimpleQueue()
        for _ in range(streams):
            self._idle.put(compiled.create_infer_request())
        self._compiled = compiled

    def __call__(self, images: np.ndarray) -> np.ndarray:
        images = np.ascontiguousarray(images)  # shared with OpenVINO, alive until the result is copied
        request = self._idle.get()
        try:
            with self._binding:
                request.set_input_tensor(self._tensor(images, shared_memory=True))
                request.start_async()
            request.wait()  # releases the GIL; the other requests run meanwhile
            with self._binding:
                return np.array(request.get_output_tensor().data, dtype=np.float32)  # a copy: the buffer is reused
        finally:
            self._idle.put(request)


def _openvino():
    """``openvino``, imported without its usage telemetry.

    Its package init imports its model converter, which sends a "general_import" event to
    Google Analytics and starts two sender threads unless the user opted out (a file in
    ``~/intel``). The converter falls back to the no-op stub it ships when
    ``openvino_telemetry`` cannot be imported, so that import is refused while ``openvino``
    loads: a robot that runs offline sends nothing anywhere.
    """
    if "openvino" not in sys.modules and "openvino_telemetry" not in sys.modules:
        sys.modules["openvino_telemetry"] = None  # type: ignore[assignment]  # "import" raises ImportError
        try:
            import openvino  # noqa: F401
        finally:
            del sys.modules["openvino_telemetry"]
    import openvino as ov

    return ov


def build_runtime(name: str, model: bytes, threads: int) -> OnnxRuntimeBackbone | OpenVinoBackbone:
    """The runtime ``name`` ("onnxruntime" or "openvino") on the ONNX ``model``."""
    if name == "onnxruntime":
        return OnnxRuntimeBackbone(model)
    if name == "openvino":
        return OpenVinoBackbone(model, streams=threads)
    raise ValueError(f"no export runtime {name!r} (onnxruntime or openvino)")
