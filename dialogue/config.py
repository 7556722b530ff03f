"""The configuration tree: one pydantic model, loaded from YAML, defaults = the paper.

Every component receives its own section explicitly; nothing reads a global.
Unknown keys are rejected, and a broken file names the file, the line and the key:

>>> Config().costs.inform, Config().threshold.minimum, Config().soinn.eta
(5.0, 0.9, 1.001)
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, model_validator

from robotio.yamlfile import StrictModel, load_yaml_model
from vision.config import DatasetConfig, FeatureConfig, SoinnConfig

__all__ = [
    "PROJECT_ROOT",
    "AsrConfig",
    "Config",
    "CostConfig",
    "DialogueConfig",
    "PathsConfig",
    "ProtocolConfig",
    "SarsaConfig",
    "ServerConfig",
    "SimulatorConfig",
    "ThresholdConfig",
    "load_config",
]

#: The checkout (or installed tree) holding grammars/, templates/, corpora/, policies/.
PROJECT_ROOT = Path(__file__).resolve().parent.parent


class CostConfig(StrictModel):
    """Tutoring cost per tutor turn (paper section 4.1, eq. 8)."""

    inform: float = Field(5.0, ge=0, description="tutor names the object")
    ack: float = Field(0.5, ge=0, description="simple confirmation: yes, right")
    reject: float = Field(0.5, ge=0, description="simple rejection: no")
    correction: float = Field(5.0, ge=0, description="rejection plus the right label in one turn")


class ThresholdConfig(StrictModel):
    """The confidence threshold the learner trusts its eyes above (section 3.3.1)."""

    initial: float = Field(1.0, description="threshold at the start of an episode")
    minimum: float = Field(0.9, description="lower bound; the paper's 0.9 stalls cost reduction late on")
    maximum: float = Field(1.0, description="upper bound")
    step: float = Field(0.02, gt=0, description="size of one raise / lower action")
    fixed: float = Field(1.0, description="the FT baseline's threshold: always ask")
    setting: Literal["FT", "RT", "RLT"] = Field("RLT", description="which threshold policy the learner uses")
    cost_weight: float = Field(1.0, ge=0, le=1, description=(
        "RLT reward = rescaled Acc_loc x (1 - cost_weight x the bin's cost share), the cost share being "
        "the bin's tutoring cost over one inform per object, at most 1; 0 = the printed accuracy-only reward"))

    state: tuple[str, ...] = Field(("curThreshold", "levelRel", "confidence"), min_length=2, description=(
        "the threshold MDP's state features: curThreshold and levelRel (the paper's; [curThreshold, levelRel] is "
        "the printed state), by default followed by confidence, which met more of the paper's claim "
        "(docs/experiment-batched); optionally followed by "
        "known (classes the eyes know), step (the bin's index) or confidence (the last bin's mean object "
        "confidence), each in a few buckets (dialogue.policies.threshold.SIGNALS)"))

    learning_rate_decay: float = Field(0.005, ge=0, description=(
        "SARSA learning-rate decay of the threshold MDP (alpha_t = sarsa.learning_rate / (1 + decay x episode)); "
        "its returns are noisy, and with a constant alpha the greedy action at 1.00|1 flipped between checkpoints"))
    discount: float = Field(0.5, ge=0, le=1, description=(
        "SARSA discount of the threshold MDP (the paper gives 1 for the dialogue MDP only): its state has no "
        "time, so with 1 a state's value is mostly the bins left after it, and lower thresholds, reached later "
        "in an episode, look worse for that alone; 0.5 weighs about two bins"))

    @model_validator(mode="after")
    def _ordered(self) -> ThresholdConfig:
        if not (0.0 <= self.minimum <= self.initial <= self.maximum <= 1.0):
            raise ValueError("need 0 <= minimum <= initial <= maximum <= 1")
        extra = ("known", "step", "confidence")
        if tuple(self.state[:2]) != ("curThreshold", "levelRel") or any(f not in extra for f in self.state[2:]) \
                or len(set(self.state)) != len(self.state):
            raise ValueError(f"state must be curThreshold, levelRel, then any of {', '.join(extra)} once each; "
                             f"got {list(self.state)}")
        return self


class DialogueConfig(StrictModel):
    """The dialogue-control MDP (section 3.3.2)."""

    unconfident_below: float = Field(0.5, ge=0, le=1, description="cStatus 0 below this object confidence")
    max_turns: int = Field(10, ge=1, description="a dialogue is cut off (truncated) after this many learner turns")
    attributes: tuple[str, ...] = Field(("obj",), min_length=1, description="attributes the learner asks about, in order")
    success_reward: float = Field(10.0, description="the 10 of R_glob = 10 - Cost - Penal, earned when a dialogue settles the label")
    penalty_unanswered: float = Field(5.0, ge=0, description="Penal for leaving a tutor question unanswered (listening, asking back)")
    penalty_incoherent: float = Field(2.0, ge=0, description="Penal for an act that does not fit, e.g. acknowledging when nothing was taught")
    penalty_wild_guess: float = Field(2.0, ge=0, description="Penal for offering a label (polar, inform) with confidence under unconfident_below")
    min_visits: int = Field(10, ge=0, description="version 1 (SARSA) tables without backoff: the learned policy decides states trained at least this often, the hand-written rules the rest; a version 2 table with an 'acting' section ignores it (its coarser rows decide; the rules only where training saw nothing)")
    min_advantage: float = Field(0.5, ge=0, description="version 1 tables without backoff: the learned policy overrides the hand-written rules only where its action's value beats theirs by this much (near-equal values are noise); a version 2 table with an 'acting' section ignores it")


class SarsaConfig(StrictModel):
    """Tabular SARSA for both policies (section 3.3: epsilon 0.1, discount 1)."""

    epsilon: float = Field(0.1, ge=0, le=1)
    discount: float = Field(1.0, ge=0, le=1)
    learning_rate: float = Field(0.1, gt=0, le=1)
    learning_rate_decay: float = Field(0.0, ge=0, description="alpha_t = learning_rate / (1 + decay * t)")
    epsilon_decay: float = Field(1.0, gt=0, le=1, description="epsilon multiplied by this after each episode")
    initial_q: float = Field(0.0, description="value of a state-action pair never updated")


class SimulatorConfig(StrictModel):
    """The n-gram simulated tutor (section 4.3)."""

    order: int = Field(3, ge=1, description="n of the n-gram over dialogue acts")
    asr_noise: float = Field(0.0, ge=0, le=1, description="per-word substitution/deletion rate of simulated ASR")
    asr_deletion_share: float = Field(0.5, ge=0, le=1, description="share of ASR errors that delete the word (the rest substitute it)")
    held_out: float = Field(0.2, ge=0, lt=1, description="share of corpus dialogues held out to report the simulator's fit")


class ProtocolConfig(StrictModel):
    """The experiment of section 5."""

    train_classes: int = Field(10, ge=1)
    train_instances: int = Field(48, ge=1)
    train_bin_size: int = Field(8, ge=1)
    episodes: int = Field(5000, ge=1, description="training episodes, one pass over the training objects each")
    test_classes: int = Field(25, ge=1)
    test_instances: int = Field(143, ge=1)
    test_bin_size: int = Field(9, ge=1)
    folds: int = Field(10, ge=1)
    repeats: int = Field(2, ge=1, description="every instance is met this many times, reshuffled")
    episode_batch: int = Field(4, ge=1, description=(
        "training episodes played from one snapshot of both Q-tables, side by side in worker processes; "
        "their SARSA backups are applied after, in episode order (1: plain SARSA, one episode after "
        "another); a run depends on this, never on the number of processes"))


class AsrConfig(StrictModel):
    """Speech input: the n-best lists of a recogniser (the tablet's, or the offline one of dialogue/asr.py)."""

    min_confidence: float = Field(0.3, ge=0, le=1, description=(
        "an n-best understanding less confident than this is not understood (it teaches nothing; "
        "the learner answers as to words it could not parse); 0 accepts any. 0.3: chosen on the offline "
        "recogniser's dev set (benchmarks/asr.py), and below the top rank weight of an unscored "
        "10-best list (0.34), so a client that sends no scores is understood"))


class ServerConfig(StrictModel):
    """The robot's server (python -m dialogue serve)."""

    lessons_behind: int = Field(64, ge=0, description=(
        "lessons the memory file may lag behind, listed in session.json and learned again on load "
        "(0: the whole memory is rewritten at every lesson)"))
    checkpoint_idle_s: float = Field(1.0, gt=0, description="idle seconds after which those lessons are written")
    gather_ms: float = Field(2.0, ge=0, description=(
        "how long an open batch waits for another request while a connected WebSocket client has "
        "none in (0: no wait); clients talking at once then share one commit and one push"))
    gather_max_ms: float = Field(25.0, ge=0, description="the longest a batch stays open for those waits")


class PathsConfig(StrictModel):
    """Where data lives; relative paths are taken from the project root."""

    grammars: Path = Path("grammars")
    templates: Path = Path("templates")
    corpora: Path = Path("corpora")
    policies: Path = Path("policies")
    data: Path = Field(Path("data"), description="generated world and datasets (not committed)")
    cache: Path = Field(Path(".cache"), description="feature caches (not committed)")
    memory: Path = Field(Path("memory"), description="the robot's learned memory: classifier, log")

    def resolve(self, name: str, root: Path = PROJECT_ROOT) -> Path:
        """The absolute path of the field ``name``."""
        path = getattr(self, name)
        return path if path.is_absolute() else root / path


class Config(StrictModel):
    """The whole configuration; every field has the paper's default."""

    seed: int = Field(0, description="master seed; components derive their own generators from it")
    costs: CostConfig = CostConfig()
    threshold: ThresholdConfig = ThresholdConfig()
    dialogue: DialogueConfig = DialogueConfig()
    sarsa: SarsaConfig = SarsaConfig()
    simulator: SimulatorConfig = SimulatorConfig()
    protocol: ProtocolConfig = ProtocolConfig()
    soinn: SoinnConfig = SoinnConfig()
    features: FeatureConfig = FeatureConfig()
    dataset: DatasetConfig = DatasetConfig()
    asr: AsrConfig = AsrConfig()
    server: ServerConfig = ServerConfig()
    paths: PathsConfig = PathsConfig()


def load_config(path: str | Path | None = None) -> Config:
    """Load a YAML configuration; ``None`` gives the defaults. Partial files are fine."""
    if path is None:
        return Config()
    return load_yaml_model(path, Config)
