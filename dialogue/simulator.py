"""The simulated tutor: an n-gram model of the tutor's next acts, trained on ``corpora/``.

Paper section 4.3: the tutor's next response is predicted from the N most
recent turns plus the conditions that matter, then realised as text by the
tutor templates' frequencies. Here every turn becomes one *token*: the speaker
and its acts with each value replaced by whether it is right, ``+`` (the
object's true value) or ``-`` (anything else, typically the learner's wrong
guess)::

    L: this is a lemon, right?   polar(obj=lemon)            ->  L:polar(obj=-)
    T: no, it's a lime           reject(); inform(obj=lime)  ->  T:reject(); inform(obj=+)

so the token itself carries the conditions "is the learner's guess right?" and
"which attribute?", and the model is conditioned on the third, "who has the
initiative?" (``tutor`` when the learner's first move is to listen or the tutor
opens). A dialogue the tutor opens is read as if the learner first listened,
which is how the learner lets the tutor take the initiative in the MDP. After a
dialogue's last learner turn the tutor "says" ``</s>`` (nothing more).

The tutor stays coherent with the dialogue so far (issue 18): the rules of
``corpora/coherence/tutor.yml`` (:mod:`dialogue.tutor_rules`: confirm only a
standing right guess, reject only a standing wrong one, no question once the
learner closed, ...) give an incoherent continuation probability 0, and the
model's probabilities are renormalised over the coherent ones. Nothing is
rewritten after sampling. ``coherent=False`` keeps only the older filter that
the tutor never lies (for measuring what the table changes).

Probabilities are interpolated Witten-Bell estimates that back off from the
last ``order - 1`` tokens to fewer, then drop the initiative, then an add-one
unigram over the tutor's tokens (plus one unseen token, so held-out
perplexity is finite). The simulator knows the true label: ``+`` is written back
as the truth, ``-`` as the learner's wrong guess.

>>> from dialogue.corpus import load_corpus
>>> tutor = NgramTutor.fit(load_corpus(), order=3)
>>> from dialogue.acts import parse_acts
>>> from dialogue.state import HistoryTurn
>>> history = [HistoryTurn("L", parse_acts("polar(obj=lemon)"))]
>>> tutor.most_likely(history, {"obj": "lemon"})
(Act('ack()'),)
"""

from __future__ import annotations

import math
import zlib
from collections import Counter, defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from dialogue.acts import ACT_SLOT_RULES, Act
from dialogue.tutor_rules import MarkedAct, TutorRules, TutorState, load_tutor_rules, rules_path

__all__ = [
    "END",
    "FitReport",
    "NgramTutor",
    "TutorSimulator",
    "asr_corrupt",
    "coherence_state",
    "delexicalise",
    "fit_report",
    "held_out_split",
    "incoherent_turns",
]

END = "T:</s>"
UNSEEN = "T:<unseen>"
START = "<s>"
LISTEN_TOKEN = "L:listen()"


# ----------------------------------------------------------------------------- tokens


def _turn_token(speaker: str, acts: Iterable[Act], truth: Mapping[str, str]) -> str:
    parts = []
    for act in acts:
        if ACT_SLOT_RULES[act.name] == "attr":
            inner = ", ".join(f"attr={v}" for _, v in act.slots)
        else:
            inner = ", ".join(f"{k}={'+' if truth.get(k) == v else '-'}" for k, v in act.slots)
        parts.append(f"{act.name}({inner})")
    return f"{speaker}:" + "; ".join(parts)


def delexicalise(history: Sequence, truth: Mapping[str, str]) -> list[str]:
    """Tokens of a dialogue's turns (anything with ``.speaker`` and ``.acts``).

    Consecutive turns of one speaker are one turn; a dialogue the tutor opens
    starts with the learner listening.

    >>> from dialogue.acts import parse_acts
    >>> from dialogue.state import HistoryTurn
    >>> delexicalise([HistoryTurn("T", parse_acts("ask()")), HistoryTurn("L", parse_acts("inform(obj=pear)"))],
    ...              {"obj": "apple"})
    ['L:listen()', 'T:ask()', 'L:inform(obj=-)']
    """
    merged: list[tuple[str, list[Act]]] = []
    for turn in history:
        if merged and merged[-1][0] == turn.speaker:
            merged[-1][1].extend(turn.acts)
        else:
            merged.append((turn.speaker, list(turn.acts)))
    if merged and merged[0][0] == "T":
        merged.insert(0, ("L", [Act("listen")]))
    return [_turn_token(s, acts, truth) for s, acts in merged]


def incoherent_turns(dialogue, rules: TutorRules, default_attribute: str = "obj") -> list[tuple[object, list[str]]]:
    """The tutor turns of a dialogue (``.turns``, ``.truth``) that break ``rules``: ``[(turn, rule ids)]``.

    Consecutive turns of one speaker are read as one (as the model reads them); a broken
    group is reported at its first turn.
    """
    groups: list[list] = []
    for turn in dialogue.turns:
        if groups and groups[-1][0].speaker == turn.speaker:
            groups[-1].append(turn)
        else:
            groups.append([turn])
    state = rules.tracker(default_attribute)
    out = []
    for group in groups:
        acts = _parse_token(_turn_token(group[0].speaker, [a for t in group for a in t.acts], dialogue.truth))
        if group[0].speaker == "T":
            broken = rules.broken(state, acts)
            if broken:
                out.append((group[0], broken))
            state.tutor(acts)
        else:
            state.learner(acts)
    return out


def initiative_of(tokens: Sequence[str]) -> str:
    """``tutor`` when the learner opened by listening, else ``learner``."""
    return "tutor" if tokens and tokens[0] == LISTEN_TOKEN else "learner"


@lru_cache(maxsize=1024)
def _parse_token(token: str) -> tuple[MarkedAct, ...]:
    """A turn token back to ``((act name, ((slot, mark or attribute), ...)), ...)``."""
    body = token.split(":", 1)[1]
    if body in ("", "</s>", "<unseen>"):
        return ()
    acts = []
    for part in body.split("; "):
        name, inner = part[:-1].split("(", 1)
        slots = tuple(tuple(s.split("=", 1)) for s in inner.split(", ") if s)
        acts.append((name, slots))
    return tuple(acts)


def coherence_state(tokens: Sequence[str], rules: TutorRules, default_attribute: str = "obj") -> TutorState:
    """What the coherence rules read after the dialogue ``tokens``."""
    state = rules.tracker(default_attribute)
    for token in tokens:
        (state.tutor if token.startswith("T:") else state.learner)(_parse_token(token))
    return state


def _truthful(token: str, learner_token: str | None) -> bool:
    """Whether a tutor token is true given the learner's last turn (values marked + or -).

    Untrue: informing or acknowledging a wrong value, rejecting the right one, a bare
    "yes" to a turn that offered only wrong values, a bare "no" to one that offered only
    right ones. A tutor's own quiz (``polar(obj=-)``) is fine.
    """
    offered = {mark for name, slots in (_parse_token(learner_token) if learner_token else [])
               if name in ("polar", "inform", "ack") for key, mark in slots if key != "attr"}
    for name, slots in _parse_token(token):
        marks = {mark for key, mark in slots if key != "attr"}
        if name in ("inform", "ack") and "-" in marks:
            return False
        if name == "reject" and "+" in marks:
            return False
        if not marks and name == "ack" and offered == {"-"}:
            return False
        if not marks and name == "reject" and offered == {"+"}:
            return False
    return True


def held_out_split(dialogues: Sequence, share: float) -> tuple[list, list]:
    """Split by a hash of each id: stable whatever the corpus order or size."""
    train, test = [], []
    for d in dialogues:
        (test if zlib.crc32(d.id.encode()) % 1000 < share * 1000 else train).append(d)
    return train, test


def fit_report(dialogues: Sequence, order: int, attributes: Sequence[str], held_out: float, folds: int = 5,
               rules: TutorRules | None = None, coherent: bool = True) -> dict:
    """The simulator's fit on corpus dialogues it was not trained on (issue 18's anchor: BURCHAK's n-gram
    simulator matched 78% of human tutor turns).

    ``held_out``: the share split off by id hash (the configured split); ``folds``: the same
    by ``folds``-fold cross-validation over every dialogue about ``attributes`` only, which
    depends far less on which dialogues happen to be held out.
    """
    keep = set(attributes)
    about = [d for d in dialogues if all(set(a.attributes) <= keep for t in d.turns for a in t.acts)]
    train, test = held_out_split(about, held_out)
    model = NgramTutor.fit(train, order, attributes, coherent=coherent, rules=rules)
    report = {"order": order, "coherent": coherent, "train_dialogues": model.dialogues, **model.evaluate(test).as_dict()}
    matched = turns = 0
    log_perplexity = []
    for k in range(folds):
        fold_test = [d for d in about if zlib.crc32(d.id.encode()) % folds == k]
        fold_train = [d for d in about if zlib.crc32(d.id.encode()) % folds != k]
        if not fold_test or not fold_train:
            continue
        fit = NgramTutor.fit(fold_train, order, attributes, coherent=coherent, rules=rules).evaluate(fold_test)
        matched += fit.turn_match * fit.turns
        turns += fit.turns
        log_perplexity.append(math.log(fit.perplexity) * fit.turns)
    if turns:
        report["cross_validated"] = {"folds": folds, "turns": turns, "turn_match": round(matched / turns, 4),
                                     "perplexity": round(math.exp(sum(log_perplexity) / turns), 4)}
    return report


# ----------------------------------------------------------------------------- the model


@dataclass(frozen=True)
class FitReport:
    """How well the model predicts held-out tutor turns."""

    dialogues: int
    turns: int
    turn_match: float  # share of tutor turns whose most likely token is the real one
    perplexity: float  # exp of the mean negative log-probability of the real tokens
    incoherent: int = 0  # real tutor turns the coherence rules forbid (scored as unseen)

    def as_dict(self) -> dict[str, float | int]:
        return {"dialogues": self.dialogues, "turns": self.turns,
                "turn_match": round(self.turn_match, 4), "perplexity": round(self.perplexity, 4),
                "incoherent_real_turns": self.incoherent}


class NgramTutor:
    """Predicts the tutor's next turn token from the last ``order - 1`` tokens and the initiative."""

    def __init__(self, order: int = 3, rules: TutorRules | None = None, default_attribute: str = "obj"):
        if order < 1:
            raise ValueError(f"the n-gram order must be at least 1, got {order}")
        self.order = order
        self.rules = rules  # None: no coherence rules, only the tutor's truthfulness
        self.default_attribute = default_attribute
        self._allowed: dict[tuple, frozenset[str]] = {}  # coherence state -> the tokens it allows
        # counts[context][token]; a context is (initiative or None, *last tokens)
        self._counts: dict[tuple[str | None, ...], Counter[str]] = defaultdict(Counter)
        self._unigram: Counter[str] = Counter()
        self.vocabulary: tuple[str, ...] = ()
        self.values: dict[str, list[str]] = {}
        self.dialogues = 0

    # -- training

    @classmethod
    def fit(cls, dialogues: Iterable, order: int = 3, attributes: Iterable[str] | None = None, *,
            coherent: bool = True, rules: TutorRules | None = None) -> NgramTutor:
        """Count the corpus; with ``attributes``, keep only dialogues about those attributes.

        ``rules`` are the coherence rules (default: the project's table); ``coherent=False``
        leaves them out.
        """
        attributes = None if attributes is None else list(attributes)
        if coherent and rules is None:
            rules = load_tutor_rules()
        model = cls(order, rules if coherent else None, attributes[0] if attributes else "obj")
        keep = None if attributes is None else frozenset(attributes)
        values: dict[str, set[str]] = defaultdict(set)
        used = 0
        for d in dialogues:
            if keep is not None and not all(set(a.attributes) <= keep for t in d.turns for a in t.acts):
                continue
            used += 1
            for k, v in d.truth.items():
                values[k].add(v)
            tokens = delexicalise(d.turns, d.truth)
            if tokens and tokens[-1].startswith("L:"):
                tokens.append(END)
            model._add(tokens)
        if not used:
            raise ValueError("no corpus dialogue to train the simulated tutor on"
                             + (f" (about only {', '.join(sorted(keep))})" if keep else ""))
        model.vocabulary = tuple(sorted(model._unigram))
        model.values = {k: sorted(v) for k, v in values.items()}
        model.dialogues = used
        return model

    def _add(self, tokens: Sequence[str]) -> None:
        initiative = initiative_of(tokens)
        padded = [START, *tokens]
        for i, token in enumerate(padded):
            if not token.startswith("T:"):
                continue
            self._unigram[token] += 1
            for context in self._contexts(initiative, padded[:i]):
                self._counts[context][token] += 1

    def _contexts(self, initiative: str, before: Sequence[str]) -> list[tuple[str | None, ...]]:
        """From the most specific context to the least: (initiative, last k tokens), ..., (None,)."""
        k = min(self.order - 1, len(before))
        out = [(initiative, *before[len(before) - j:]) if j else (initiative,) for j in range(k, -1, -1)]
        return [*out, (None,)]

    # -- probabilities

    def distribution(self, tokens: Sequence[str]) -> dict[str, float]:
        """P(next tutor token | the dialogue's tokens so far), over the vocabulary plus unseen."""
        tokens = list(tokens) or [LISTEN_TOKEN]  # the tutor speaking first: the learner listened
        initiative = initiative_of(tokens)
        return dict(self._distribution(initiative, tuple([START, *tokens][-(self.order - 1):]) if self.order > 1 else ()))

    @lru_cache(maxsize=4096)  # noqa: B019 - the model is immutable after fit; cached per context
    def _distribution(self, initiative: str, before: tuple[str, ...]) -> tuple[tuple[str, float], ...]:
        vocab = [*self.vocabulary, UNSEEN]
        total = sum(self._unigram.values())
        probs = np.array([(self._unigram.get(w, 0) + 1) / (total + len(vocab)) for w in vocab])
        # Interpolate from the least specific context up (Witten-Bell).
        for context in reversed(self._contexts(initiative, before)):
            counts = self._counts.get(context)
            if not counts:
                continue
            n, types = sum(counts.values()), len(counts)
            observed = np.array([counts.get(w, 0) for w in vocab], dtype=float)
            probs = (observed + types * probs) / (n + types)
        return tuple(zip(vocab, probs.tolist(), strict=True))

    def evaluate(self, dialogues: Iterable) -> FitReport:
        """Turn match and perplexity on (held-out) dialogues' tutor turns, by the tutor's own choices.

        The probabilities are those the tutor samples from (coherent turns, renormalised),
        plus the smoothing's unseen share; a real turn the rules forbid is scored as unseen
        and counted in ``incoherent``.
        """
        matched = turns = used = incoherent = 0
        log_prob = 0.0
        for d in dialogues:
            tokens = delexicalise(d.turns, d.truth)
            if tokens and tokens[-1].startswith("L:"):
                tokens.append(END)
            used += 1
            for i, token in enumerate(tokens):
                if not token.startswith("T:"):
                    continue
                words, p = self._choices(tokens[:i], with_unseen=True)
                dist = dict(zip(words, (p / p.sum()).tolist(), strict=True))
                predicted = max((w for w in dist if w != UNSEEN), key=lambda w: dist[w])
                matched += predicted == token
                if token not in dist and token in self.vocabulary:
                    incoherent += 1
                log_prob += math.log(dist.get(token, dist[UNSEEN]))
                turns += 1
        if not turns:
            raise ValueError("no tutor turns to evaluate the simulator on")
        return FitReport(used, turns, matched / turns, math.exp(-log_prob / turns), incoherent)

    # -- acting

    def _choices(self, tokens: Sequence[str], with_unseen: bool = False) -> tuple[list[str], np.ndarray]:
        """The tutor tokens it may say next and their probabilities (unnormalised).

        With coherence rules, the tokens the rules allow after ``tokens``; without, the
        truthful ones (smoothing gives every token some mass, so without a filter a
        back-off could confirm a wrong guess). Silence (``</s>``) is always allowed.
        """
        tokens = list(tokens) or [LISTEN_TOKEN]
        dist = self.distribution(tokens)
        if self.rules is not None:
            allowed = self.allowed_tokens(tokens)
            words = [w for w in dist if w in allowed]
        else:
            learner = next((t for t in reversed(tokens) if t.startswith("L:")), None)
            words = [w for w in dist if w != UNSEEN and _truthful(w, learner)]
        words = words or [END]
        if with_unseen:
            words.append(UNSEEN)
        return words, np.array([dist[w] for w in words])

    def allowed_tokens(self, tokens: Sequence[str]) -> frozenset[str]:
        """The vocabulary's tutor tokens that the coherence rules allow after ``tokens``."""
        state = coherence_state(tokens, self.rules, self.default_attribute)
        key = state.key()
        allowed = self._allowed.get(key)
        if allowed is None:
            allowed = frozenset(w for w in self.vocabulary if self.rules.allows(state, _parse_token(w)))
            self._allowed[key] = allowed
        return allowed

    def sample_token(self, tokens: Sequence[str], rng: np.random.Generator) -> str:
        words, p = self._choices(tokens)
        return words[int(rng.choice(len(words), p=p / p.sum()))]

    def realise_token(self, token: str, history: Sequence, truth: Mapping[str, str],
                      rng: np.random.Generator | None = None) -> tuple[Act, ...]:
        """Write a token's marks back as values: ``+`` the truth, ``-`` the learner's wrong guess."""
        acts = []
        for name, slots in _parse_token(token):
            filled = []
            for key, mark in slots:
                if key == "attr":
                    filled.append((key, mark))
                    continue
                value = truth.get(key) if mark == "+" else self._wrong_value(key, history, truth, rng)
                if value is not None:
                    filled.append((key, value))
            if ACT_SLOT_RULES[name] == "values+" and not filled:
                continue  # nothing left to inform about: drop the act rather than invent one
            acts.append(Act(name, tuple(filled)))
        return tuple(acts)

    def _wrong_value(self, key: str, history: Sequence, truth: Mapping[str, str],
                     rng: np.random.Generator | None) -> str | None:
        for turn in reversed(history):
            for act in turn.acts:
                value = act.get(key) if ACT_SLOT_RULES[act.name] != "attr" else None
                if value is not None and value != truth.get(key):
                    return value
        others = [v for v in self.values.get(key, []) if v != truth.get(key)]
        if not others:
            return None
        return others[int(rng.integers(len(others)))] if rng is not None else others[0]

    def respond(self, history: Sequence, truth: Mapping[str, str], rng: np.random.Generator) -> tuple[Act, ...]:
        """Sample the tutor's next acts after ``history`` (empty: the tutor says nothing)."""
        token = self.sample_token(delexicalise(history, truth), rng)
        return self.realise_token(token, history, truth, rng)

    def most_likely(self, history: Sequence, truth: Mapping[str, str]) -> tuple[Act, ...]:
        words, p = self._choices(delexicalise(history, truth))
        return self.realise_token(words[int(p.argmax())], history, truth)


def load_corpus_rules(corpora) -> TutorRules:
    """The coherence table beside a corpus folder, else the project's."""
    path = rules_path(corpora)
    return load_tutor_rules(path if path.exists() else None)


# ----------------------------------------------------------------------------- text and ASR noise


def asr_corrupt(text: str, rate: float, rng: np.random.Generator, vocabulary: Sequence[str],
                deletion_share: float = 0.5) -> str:
    """Simulated recognition errors: each word is deleted or substituted with probability ``rate``.

    >>> asr_corrupt("this is an apple", 0.0, np.random.default_rng(0), ["pear"])
    'this is an apple'
    >>> asr_corrupt("this is an apple", 1.0, np.random.default_rng(0), ["pear"], deletion_share=0.0)
    'pear pear pear pear'
    """
    if not 0.0 <= rate <= 1.0:
        raise ValueError(f"an ASR error rate must lie in [0, 1], got {rate}")
    out = []
    for word in text.split():
        if rate and rng.random() < rate:
            if not vocabulary or rng.random() < deletion_share:
                continue
            out.append(vocabulary[int(rng.integers(len(vocabulary)))])
        else:
            out.append(word)
    return " ".join(out)


class TutorSimulator:
    """The simulated tutor as a dialogue partner: acts, their words, optional ASR noise.

    ``nlg`` (tutor templates) realises the acts; with ``asr_noise > 0`` the words
    are corrupted and understood again by ``nlu``, so the learner hears what a
    recogniser would have heard.
    """

    def __init__(self, model: NgramTutor, nlg=None, nlu=None, asr_noise: float = 0.0,
                 deletion_share: float = 0.5, vocabulary: Sequence[str] = ()):
        if asr_noise and (nlg is None or nlu is None):
            raise ValueError("simulated ASR noise needs the tutor templates (nlg) and the NLU")
        self.model = model
        self.nlg = nlg
        self.nlu = nlu
        self.asr_noise = asr_noise
        self.deletion_share = deletion_share
        self.vocabulary = tuple(vocabulary)

    @classmethod
    def from_config(cls, config, corpus=None, with_text: bool = True) -> TutorSimulator:
        """Train on the configured corpus; load tutor templates (and the NLU for ASR noise)."""
        from dialogue.corpus import load_corpus

        folder = config.paths.resolve("corpora")
        corpus = corpus if corpus is not None else load_corpus(folder)
        model = NgramTutor.fit(corpus.dialogues, config.simulator.order, config.dialogue.attributes,
                               rules=load_corpus_rules(folder))
        nlg = nlu = None
        if with_text or config.simulator.asr_noise:
            from dialogue.nlg import load_nlg
            from dialogue.nlu import load_nlu

            # one NLU, from the configured grammars: the NLG's value forms and the noisy ear
            grammar_nlu = load_nlu(config.paths.resolve("grammars"))
            nlg = load_nlg(config.paths.resolve("templates"), corpus, speaker="tutor", nlu=grammar_nlu)
            if config.simulator.asr_noise:
                nlu = grammar_nlu
        words = sorted({w for _, t in corpus.turns("T") for w in t.text.lower().split()})
        return cls(model, nlg, nlu, config.simulator.asr_noise, config.simulator.asr_deletion_share, words)

    def respond(self, history: Sequence, truth: Mapping[str, str],
                rng: np.random.Generator) -> tuple[tuple[Act, ...], str, tuple[Act, ...]]:
        """``(acts meant, words heard, acts the learner understands)`` of the tutor's next turn."""
        meant = self.model.respond(history, truth, rng)
        if self.nlg is None:
            return meant, "", meant
        context = history[-1].acts if history else ()  # the learner's last turn
        text = self.nlg.realise(meant, rng, context) if meant else ""
        if not self.asr_noise or not text:
            return meant, text, meant
        heard = asr_corrupt(text, self.asr_noise, rng, self.vocabulary, self.deletion_share)
        return meant, heard, tuple(self.nlu.parse(heard, context))
