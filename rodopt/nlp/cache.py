"""The in-memory cache of built NLPs: a second solve of the same structure (supports, N,
options; new numbers) reuses the solver instead of building the graph again."""
from __future__ import annotations

from collections import OrderedDict
from typing import Callable, Optional

from .batch import BatchNLP
from .build import RodNLP
from .compiled import compiled_nlp
from .ipopt import EXPAND_AFTER
from .stack import StackedNLP
from .structure import Structure

_CACHE: "OrderedDict[tuple, object]" = OrderedDict()
#: how often each cached NLP was reused (``rodopt.nlp.ipopt.EXPAND_AFTER``)
_HITS: dict = {}
#: how many built NLPs are kept (least recently used dropped first)
CACHE_SIZE = 16


def cached(key, build: Callable[[], object]) -> tuple[object, bool]:
    """The cached object of ``key`` (built by ``build`` if absent) and whether it was
    already there."""
    if key in _CACHE:
        _CACHE.move_to_end(key)
        obj = _CACHE[key]
        _HITS[key] = hits = _HITS.get(key, 0) + 1
        if hits == EXPAND_AFTER and hasattr(obj, "expand"):  # reused: worth the SX graph
            obj.expand()
        return obj, True
    obj = _CACHE[key] = build()
    _HITS[key] = 0
    while len(_CACHE) > CACHE_SIZE:
        _HITS.pop(_CACHE.popitem(last=False)[0], None)
    return obj, False


def get_nlp(st: Structure, ipopt: dict, graph: str = "mx", jit: bool = False) -> tuple:
    """The NLP of ``st`` under IPOPT options ``ipopt`` and whether it was cached;
    ``jit``: compiled, through the on-disk cache of ``rodopt.nlp.compiled``."""
    def build():
        return compiled_nlp([st], ipopt, graph) if jit else RodNLP(st, ipopt, graph=graph)
    return cached((st, tuple(sorted(ipopt.items())), graph, jit), build)


def get_stacked(structures: list, ipopt: dict, jit: bool = False) -> tuple:
    """The ``StackedNLP`` of these structures (``jit``: compiled) and whether it was cached."""
    def build():
        return compiled_nlp(list(structures), ipopt) if jit else StackedNLP(structures, ipopt)
    return cached(("stack", tuple(structures), tuple(sorted(ipopt.items())), jit), build)


def get_batch(structures: list, K: int, ipopt: dict, jit: bool = False, max_iter: Optional[int] = None) -> tuple:
    """The ``BatchNLP`` of K points of these structures (one, or Richardson levels) and
    whether it was cached: a map of the point's functions (``rodopt.nlp.batch``), built in
    milliseconds and kept on the point's NLP (one per K and ``max_iter``, as long as that
    NLP is cached), so that a sweep's groups of every size do not push built NLPs out of
    the cache.  ``max_iter``: the batch's own IPOPT iteration limit (default ``ipopt``'s);
    the point's NLP keeps ``ipopt``."""
    base = (get_nlp(structures[0], ipopt, jit=jit)[0] if len(structures) == 1
            else get_stacked(structures, ipopt, jit)[0])
    batches = base.__dict__.setdefault("_batches", {})
    key = (int(K), ipopt["max_iter"] if max_iter is None else int(max_iter))
    if key in batches:
        return batches[key], True
    batches[key] = batch = BatchNLP(base, K, {**ipopt, "max_iter": key[1]})
    return batch, False


def clear_cache() -> None:
    """Forget all built NLPs."""
    _CACHE.clear()
    _HITS.clear()
