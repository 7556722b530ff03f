"""Configuration of the vision side: the LB-SOINN, the CNN features, the datasets.

These are sections of the one configuration tree (:class:`dialogue.config.Config`);
they live here so that ``vision`` stays usable, and configurable, on its own.
Defaults reproduce the paper (Vanzo et al. 2018) and, where it is silent, the
LB-SOINN/ESOINN papers as summarised in ``shared/research/soinn.md`` section 5.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from robotio.yamlfile import StrictModel

__all__ = ["DatasetConfig", "FeatureConfig", "SoinnConfig"]


class SoinnConfig(StrictModel):
    """LB-SOINN parameters (see :class:`vision.soinn.LBSOINN` for their roles)."""

    lambda_: int = Field(200, alias="lambda", ge=1, description="inputs between denoising / load-balancing passes (ESOINN optdigits setting)")
    age_max: int = Field(50, ge=1, description="edges older than this are removed")
    c1: float = Field(0.001, ge=0, description="denoise factor for nodes with two neighbours")
    c2: float = Field(1.0, ge=0, description="denoise factor for nodes with one neighbour")
    eta: float = Field(1.001, gt=1.0, description="eq. (3): Euclidean weight is eta**-d, cosine weight 1 - eta**-d")
    load_ratio: float = Field(3.0, gt=1.0, description="a node winning more than load_ratio x its class mean is split")
    threshold_scale: float = Field(1.5, gt=0, description="similarity thresholds are multiplied by this in the test that makes an input a new node (ours; 1: SOINN/ESOINN, which at d = 1280 keeps about 80% of an object's views as nodes; 1.5 with denoising about 6%; see vision.soinn Q14)")
    denoise: bool = Field(True, description="ESOINN's periodic removal of low-density and isolated nodes (never a class's last min_class_nodes nodes); with threshold_scale 1 it deletes most nodes of a supervised network (see vision.soinn Q7)")
    load_balance: bool = Field(True, description="periodic insertion of nodes next to overloaded ones")
    min_class_nodes: int = Field(3, ge=0, description="denoising never takes a class below this many nodes (ours: keeps classes taught in one short dialogue)")
    distance_floor: float = Field(1e-12, gt=0, description="eq. (1): D is floored at this before its inverse (D <= 0 happens; ours)")
    batch_size: int = Field(256, ge=1, description="inputs per learning mini-batch; speed only, the result is the same")
    decision: Literal["confidence", "nearest"] = Field("confidence", description="how one image is labelled: eq. (1)'s most confident class (the paper; its vote shares are safer to trust) or the nearest node's label (4 points more accurate on digits; see vision.soinn)")
    class_nodes: int | None = Field(2, ge=1, description="eq. (1) averages the inverse distance over each class's this many nodes nearest the image (ours; None: over all of the class's nodes, the paper). A compact memory's classes have nodes of every instance taught, and averaging over all of them dilutes the class the image is near: on the embedded world, 3 folds, unseen objects after 3/4/5 taught instances 0.772/0.798/0.798 at 2 against 0.719/0.693/0.763 with all nodes. See vision.soinn Q15")
    unknown_beyond: float | None = Field(4.5, ge=0, description="a view whose cosine distance to its nearest node is more than this many times the memory's own scale (the mean cosine distance at which the inputs it learned met their nearest node) votes for no class, and an object at least half of whose views are that far is unknown (label None, confidence 0: the robot asks 'what is this?'); None or 0: off (the paper). See vision.soinn Q13")

    model_config = {"extra": "forbid", "frozen": True, "populate_by_name": True}


class FeatureConfig(StrictModel):
    """The CNN feature extractor shared by the RGB and the depth channel."""

    backbone: str = Field("efficientnet-lite0", description="'efficientnet-lite0' or a path to a TorchScript file")
    image_size: int = Field(224, ge=32, description="square CNN input side, pixels")
    batch_size: int = Field(4, ge=1, description="images per CNN forward pass (4 was fastest on a shared 2-core Zen 4, "
                            "in bfloat16 and float32; 8: as fast to 1.2x slower, 16: about 1.4x slower)")
    threads: int = Field(2, ge=1, description="CPU threads for the CNN: batches run side by side, one torch thread each")
    channels_last: bool = Field(True, description="NHWC memory layout: about 1.5x faster CNN inference on CPU")
    precision: Literal["auto", "float32", "bfloat16"] = Field(
        "auto", description="CNN arithmetic: 'auto' = bfloat16 only where the CPU has it natively (AVX512-BF16 "
        "or AMX flags) and a short measurement on first use shows it at least 10% faster than the fastest "
        "float32 runtime, else float32 (the choice is cached per CPU and backbone, see vision.autotune); "
        "bfloat16 runs under torch's CPU autocast (the first layers stay float32, see vision.features), "
        "features within cosine 0.999 of float32; features are float32 either way, cached apart")
    runtime: Literal["auto", "torch", "onnxruntime", "openvino"] = Field(
        "auto", description="what runs the CNN: 'torch', or the same weights exported once to ONNX and run by "
        "ONNX Runtime or OpenVINO (2-3x faster than torch on a 2-core Xeon; float32 features equal to torch's "
        "to rounding, so they share its cache); 'auto' = the fastest of those installed, measured once per CPU "
        "and backbone; user-supplied networks always run on torch")
    input_mean: tuple[float, float, float] = Field((127.0, 127.0, 127.0), description="per-channel value subtracted from 0-255 pixels (Lite0: inception-style)")
    input_std: tuple[float, float, float] = Field((128.0, 128.0, 128.0), description="per-channel divisor after the mean is subtracted")
    normals_blur: int = Field(7, ge=0, description="Gaussian kernel (odd, 0 = none) smoothing depth before normals")
    runtime_cache: str | None = Field(None, description="folder of the runtime choices (what 'auto' measured on "
                                      "this CPU) and the exported networks; they describe the machine, not a dataset, "
                                      "so every feature cache (paths.cache) shares them; default: the project's "
                                      ".cache/runtimes")
    min_contrast: float = Field(1.0, ge=0, description="a view channel whose values vary less than this "
                                "(standard deviation, grey levels or mm) shows nothing: a blank, grey or black frame")
    min_structure: float = Field(0.5, ge=0, le=1, description="a view channel whose neighbouring pixels correlate "
                                 "less than this shows nothing: random noise (real views: 0.82 and more); a view "
                                 "none of whose channels shows anything gets zero features, which the memory never "
                                 "trusts (vision.preprocess.shows_nothing)")

    @model_validator(mode="after")
    def _odd_blur(self) -> FeatureConfig:
        if self.normals_blur and self.normals_blur % 2 == 0:
            raise ValueError("normals_blur must be odd (or 0 for none)")
        if self.precision == "bfloat16" and self.runtime not in ("auto", "torch"):
            raise ValueError(f"precision 'bfloat16' runs on the torch runtime only, not on runtime {self.runtime!r} "
                             "(use runtime 'torch' or precision 'float32')")
        return self


class DatasetConfig(StrictModel):
    """The paper's sampling of each object's views (section 4.2) and the embedded world."""

    images_per_object: int = Field(120, ge=1, description="random views kept per object instance")
    learn_fraction: float = Field(0.5, gt=0, le=1, description="share of an object's views used for learning")
    test_fraction: float = Field(0.25, gt=0, le=1, description="share of an object's views used for classification")
    world_seed: int = Field(0, description="seed of the embedded synthetic world")
    sampling_seed: int = Field(0, description="seed of the per-object view sampling and shuffling")
    world_workers: int = Field(0, ge=0, description="processes generating the world (0 = one per CPU)")

    @model_validator(mode="after")
    def _fractions_fit(self) -> DatasetConfig:
        if self.learn_fraction + self.test_fraction > 1.0 + 1e-9:
            raise ValueError("learn_fraction + test_fraction must not exceed 1")
        return self
