"""One way to write a check: compare the answer with the reference, then name the slip it equals.

A hidden case computes, on inputs the student cannot see, the reference's output
and the outputs of the usual slips (the same computation with one thing wrong,
each paired with its one-line hint in the student's words), and returns

    diagnose(got, want, slips, "delta with a fall at t = 2")

which is ``None`` when ``got`` is right and otherwise one line, found in this order:

1. the form: ``None``, not numbers, the wrong shape, NaN or infinity (``compare``'s
   words, or the case's own ``nonfinite`` hint, which may scan slips of its own);
2. the slips: the hint of the first slip whose output the answer equals (a slip
   whose output equals the reference's on these inputs cannot be told from the
   right answer and is passed over);
3. the difference: ``compare``'s "at index i got x, expected y", or the case's
   own ``otherwise`` hint.

An exercise's ``Form`` (what the answer must be: an array, a tensor, one number
or a list, or any of several; of floats; of the reference's shape; leaving its
inputs as they were) is the one declarative spec of step 1: ``form_hint`` turns
it into hints in three steps, with the reasons the later cells give, and
``Form.call`` runs the answer on copies of its inputs and names those it changed;
a check passes both as ``diagnose(..., form=FORM, changed=changed)``.

``diagnose_behaviour`` does steps 2 and 3 for what is compared with ``==`` rather
than as numbers (when a callback stopped training). Where a slip must also explain
the answer on other inputs before it is named, the case leaves it out of ``slips``,
which may be a generator: it is run only once the answer is found wrong.
``helpers/checks/GUIDE.md`` shows a case written with it.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Literal, TypeVar

import numpy as np
import numpy.typing as npt

from helpers.checks import Hint, as_array, compare

__all__ = ["Form", "diagnose", "diagnose_behaviour", "first_slip", "form_hint", "kind_of"]

T = TypeVar("T")
Slips = Iterable[tuple[str | Hint, object]]
"""(hint (a ``Hint`` in three steps, or one line), the slip's output on the case's inputs: a tensor, an array, a list
or a number)."""
Match = Callable[[np.ndarray, np.ndarray], bool]
"""``match(answer, slip_output)``: does the answer equal this slip's output (both float64 arrays)?"""


Kind = Literal["array", "tensor", "number", "list"]
KIND_WORDS: dict[str, str] = {"array": "a numpy array", "tensor": "a torch tensor", "number": "one number",
                              "list": "a list of numbers"}
ACCEPTS: dict[str, tuple[str, ...]] = {"array": ("array",), "tensor": ("tensor",), "list": ("list",),
                                      "number": ("number", "array", "tensor")}
"""What ``kind_of`` may say of an answer of each kind (one number may be a 0-d array or tensor)."""
TYPE_WORDS: dict[str, str] = {"ndarray": "numpy array", "Tensor": "torch tensor", "NoneType": "None"}


@dataclass(frozen=True)
class Form:
    """What an exercise's answer must be before its values are compared; ``form_hint`` reads it.

    ``kind``: ``"array"`` (a numpy array), ``"tensor"`` (a torch tensor; of one element where the reference is
    one number, unless ``one_element`` is False), ``"number"`` (a Python or numpy number, or a 0-d array or tensor)
    or ``"list"`` (a list, tuple or 1-d numpy array of plain numbers, not tensors); or a tuple of them, each of which
    the later cells accept (the first is the one the hints ask for).
    ``result`` names the answer in words ("the returns-to-go,
    one per step"); ``why`` says what the later cells do with it, which is why the kind matters ("the next cells
    compute G - b and G.mean() on it"); ``shape`` says in words how its shape follows from the inputs (the shape
    itself is the reference's); ``formula`` is what to compute, for the fix when no usual slip explains a wrong
    answer. ``dtype``: ``"float"`` (integers would round the answer) or ``"real"`` (integers are fine).
    ``grad``: the input the answer's gradient must reach (a tensor answer), or ``""``. ``unchanged``: the
    arguments the answer must leave as they were (``args``: the names of all its arguments, in order, for
    ``call``). ``revisit``: the idea of the notebook to go back to, in words, for a wrong answer no usual slip
    explains. ``kind_fix``: the fix for an answer of another kind, in the exercise's own words (default: one per
    kind). ``reversed_view``: accept an array with negative strides (``G[::-1]``), which ``torch.as_tensor``
    refuses.
    """

    name: str
    kind: Kind | tuple[Kind, ...]
    result: str
    why: str
    shape: str = ""
    formula: str = ""
    dtype: Literal["float", "real"] = "float"
    grad: str = ""
    unchanged: tuple[str, ...] = ()
    reversed_view: bool = False
    one_element: bool = True
    args: tuple[str, ...] = ()
    revisit: str = ""
    kind_fix: str = ""

    def __post_init__(self) -> None:
        if not self.kinds or any(kind not in KIND_WORDS for kind in self.kinds):
            raise ValueError(f"Form.kind must be one of {', '.join(KIND_WORDS)}, or a tuple of them; got {self.kind!r}")
        if self.dtype not in ("float", "real"):
            raise ValueError(f"Form.dtype must be 'float' or 'real', got {self.dtype!r}")
        if self.args and not set(self.unchanged) <= set(self.args):
            raise ValueError(f"Form.unchanged names arguments that are not in args: {self.unchanged} of {self.args}")

    @property
    def kinds(self) -> tuple[str, ...]:
        """The kinds the later cells accept, the one the hints ask for first."""
        return (self.kind,) if isinstance(self.kind, str) else tuple(self.kind)

    def call(self, fn: Callable[..., T], *args: object) -> tuple[T, tuple[str, ...]]:
        """``fn`` called on copies of ``args`` (named ``self.args``, in order): its answer, and which of the
        arguments in ``unchanged`` it changed in place (what ``diagnose`` takes as ``changed``)."""
        if len(args) != len(self.args):
            raise ValueError(f"{self.name} takes {len(self.args)} arguments ({', '.join(self.args)}), got {len(args)}")
        given = [_copy(a) for a in args]
        got = fn(*given)
        changed = tuple(name for name, a, g in zip(self.args, args, given, strict=True)
                        if name in self.unchanged and not _same(a, g))
        return got, changed


def _copy(x: object) -> object:
    """A copy of an argument that the answer may change without touching the case's own (arrays, tensors, dicts)."""
    if hasattr(x, "clone") and hasattr(x, "detach"):
        return x.clone()  # a tensor keeps its graph: the gradient still reaches the case's parameters
    if isinstance(x, np.ndarray):
        return x.copy()
    if isinstance(x, (list, dict)):
        return type(x)(x)
    return x


def _same(a: object, b: object) -> bool:
    """True if the case's argument ``a`` and the copy the answer was given, ``b``, still hold the same values."""
    if isinstance(a, dict):
        return a == b
    x, y = as_array(a), as_array(b)
    if x is None or y is None:
        return a == b
    return x.shape == y.shape and bool(np.array_equal(x, y, equal_nan=True))


def kind_of(x: object) -> str:
    """The kind of ``x`` in ``Form``'s words, or its type's name if it is none of them."""
    if isinstance(x, (str, bytes)):
        return "text"
    if type(x).__module__.split(".")[0] == "torch" and hasattr(x, "requires_grad"):
        return "tensor"
    if isinstance(x, np.ndarray):
        return "array"
    if isinstance(x, (numbers.Real, np.number)) and not isinstance(x, (bool, np.bool_)):
        return "number"
    if isinstance(x, (list, tuple)):
        return "list"
    return type(x).__name__


def _changed_hint(form: Form, arg: str) -> Hint:
    return Hint(f"{form.name} changes the {arg} it was given, so the caller's {arg} is no longer as it was",
                f"an in-place operation on {arg}: {arg} -= ..., {arg} /= ..., {arg}[t] += ..., a pop or a del "
                "writes into the caller's own",
                f"compute the result into new variables and leave {arg} as it was: never {arg} -= ..., "
                f"{arg}[i] = ... or {arg}.pop(...) (or start from a copy of {arg})")


def _kind_hint(form: Form, got: object, kind: str) -> Hint:
    """The hint for an answer of another kind than ``form.kind`` (text, a tensor for an array, a list...)."""
    first = form.kinds[0]
    want = " or ".join(KIND_WORDS[k] for k in form.kinds)
    typename = TYPE_WORDS.get(type(got).__name__, type(got).__name__)
    fix = {"array": "build it with numpy and return it: np.array(values, dtype=float), or np.zeros(n) filled in",
           "tensor": "return the torch tensor itself: no .item(), .numpy() or float() on it",
           "number": "return one number: float(...) of the result",
           "list": "return the list itself, one float per entry (list(...) of them)"}[first]
    fix = form.kind_fix or fix
    if kind == "text":
        return Hint(f"{form.name} gives back text, not numbers", f"it returned the {typename} {str(got)[:30]!r}", fix)
    if first == "tensor" and form.grad and kind in ("number", "array"):
        return Hint(f"{form.name} gives back a plain number, so no gradient can flow back through it",
                    f"it returned a {typename}, not a tensor: {form.why}", fix)
    said = {"tensor": "a torch tensor", "array": "a numpy array", "number": "a plain number",
            "list": f"a Python {typename}"}.get(kind, f"a {typename}")
    return Hint(f"{form.name} gives back {said}, but the later cells need {want}",
                f"it returned a {typename}: {form.why}", fix)


def _shape_hint(form: Form, shape: tuple[int, ...], want: tuple[int, ...]) -> Hint:
    words = form.shape or f"the shape of {form.result}"
    if not want:
        fix = f"reduce it to one number: {words}; return one number, not an array of them"
    elif len(shape) > len(want):
        fix = f"drop the extra axis ([:, 0] or .squeeze()): {words}, shape {want}"
    else:
        fix = f"return an array of shape {want}: {words}"
    return Hint(f"{form.name} gives back the wrong number of values: {words}",
                f"the value returned has shape {shape}, expected {want}", fix)


def _array_hint(form: Form, got: object, kind: str, shape: tuple[int, ...] | None) -> Hint | None:
    """The hint for an array or tensor of the right kind that is not numbers, of the wrong shape or dtype."""
    raw = got.detach().cpu().numpy() if hasattr(got, "detach") else got  # a tensor's numbers, or the array
    dtype = np.asarray(raw).dtype
    if dtype.kind not in "iuf":
        return Hint(f"{form.name} gives back an array of something other than numbers",
                    f"its entries have dtype {dtype}", "build it from the numbers themselves, as floats")
    arr = np.asarray(as_array(got))
    # a tensor of shape (1,) backward()s as well as one of shape (); a form of one number wants the number itself
    one_number = shape == () and kind == "tensor" and arr.size == 1 and form.one_element and "tensor" in form.kinds
    if shape is not None and arr.shape != shape and not one_number:
        return _shape_hint(form, arr.shape, shape)
    if form.dtype == "float" and dtype.kind in "iu":
        return Hint(f"{form.name} rounds its results to whole numbers",
                    f"the array it returns has the integer dtype {dtype}",
                    "create it with a float dtype: np.zeros(len(x)), or dtype=float, not np.zeros_like(x) of "
                    "integer inputs")
    if isinstance(got, np.ndarray) and not form.reversed_view and any(stride < 0 for stride in got.strides):
        return Hint(f"{form.name} gives back a reversed view of another array, which the later cells cannot "
                    "turn into a tensor", "the value returned has negative strides (a [::-1] slice or np.flip): "
                    "torch.as_tensor refuses them", "return a copy: np.array(G[::-1]) or G[::-1].copy()")
    if kind == "tensor" and form.grad and not getattr(got, "requires_grad", False):
        return Hint(f"no gradient flows back from {form.name}'s result to its {form.grad}, so the update cannot "
                    "change the policy", f"the result was cut from the graph of {form.grad} on the way",
                    f"keep it a torch expression of {form.grad}: no .detach(), .item(), numpy or torch.no_grad() "
                    "on them")
    return None


def _list_hint(form: Form, items: list[object]) -> Hint | None:
    """The hint for a list whose entries are not plain numbers."""
    for i, item in enumerate(items):
        kind = kind_of(item)
        if kind == "tensor":
            return Hint(f"the values in the list {form.name} gives back are torch tensors, not plain numbers",
                        f"entry {i} is a tensor: {form.why}", "append float(...) of each value")
        if kind != "number":
            return Hint(f"each entry of the list {form.name} gives back should be one number",
                        f"entry {i} is a {type(item).__name__}", "append float(...) of each value")
    return None


def form_hint(form: Form, got: object, shape: tuple[int, ...] | None, changed: Iterable[str] = ()) -> Hint | None:
    """The hint if ``got`` does not have ``form`` (or changed the arguments named in ``changed``), else None.

    In this order: an argument changed in place, None, another kind, not numbers, the wrong shape (``shape``, the
    reference's; None: not checked), integers where floats are needed, a reversed view, no gradient.
    """
    for arg in changed:
        return _changed_hint(form, arg)
    if got is None:
        return Hint(f"{form.name} gives back nothing: it returned nothing, where it should return {form.result}",
                    "the end of the function: no return statement, or a return before the result is computed",
                    f"end {form.name} with return followed by the result")
    kind = kind_of(got)
    if isinstance(got, np.ndarray) and got.ndim == 1 and "list" in form.kinds and "array" not in form.kinds:
        kind = "list"
    if kind not in {k for want in form.kinds for k in ACCEPTS[want]}:
        if isinstance(got, (numbers.Real, np.number)) and kind == "number" and shape:
            return Hint(f"{form.name} gives back one number, but it should give {form.result}",
                        f"it returned {float(got):.6g}; expected shape {shape}",
                        f"return {form.shape or 'the whole array'}: an array of shape {shape}")
        return _kind_hint(form, got, kind)
    if isinstance(got, (list, tuple, np.ndarray)) and kind == "list":
        said = _list_hint(form, list(got))
        size = np.shape(got) if said is None else ()
        return said or (None if shape is None or size == shape else _shape_hint(form, size, shape))
    if kind == "number":
        return None if shape in (None, ()) else _shape_hint(form, (), shape)
    return _array_hint(form, got, kind, shape)


def first_slip(
    got: T, want: T, slips: Iterable[tuple[str | Hint, T]], same: Callable[[T, T], bool]
) -> str | Hint | None:
    """The hint of the first slip whose output is ``same`` as ``got`` and not as ``want``, else None."""
    for hint, output in slips:
        if not same(want, output) and same(got, output):
            return hint
    return None


def diagnose(
    got: object,
    want: npt.ArrayLike,
    slips: Slips,
    what: str,
    *,
    atol: float = 1e-6,
    rtol: float = 1e-5,
    match: Match | None = None,
    nonfinite: str | Hint | Callable[[np.ndarray], str | Hint | None] | None = None,
    otherwise: Callable[[np.ndarray], str | Hint | None] | None = None,
    form: Form | None = None,
    changed: Iterable[str] = (),
) -> str | Hint | None:
    """None if ``got`` equals ``want`` (to ``atol``, ``rtol``); else the hint that says why not.

    ``what`` names the answer in ``compare``'s hints ("delta with a fall at t = 2 has shape ...").
    ``match`` replaces "same shape and ``allclose`` to ``atol``, ``rtol``" as the test of a slip
    (to compare only where the reference is finite, say). ``nonfinite`` is the hint for an answer of
    the right shape with NaN or infinity in it, or a function of the answer returning it (None: say
    "contains NaN or infinity"); ``otherwise`` is a function of the answer that returns the hint when
    no slip matches (None: ``compare``'s generic difference).
    With ``form`` (the exercise's ``Form``), step 1 is ``form_hint``'s (``changed``: the arguments the answer
    changed in place), and the generic NaN and difference hints come in three steps, the fix from ``form.formula``.
    """
    ref = np.asarray(want, dtype=np.float64)
    if form is not None:
        form_said = form_hint(form, got, ref.shape, changed)
        if form_said is not None:
            return form_said
        numbers_of = as_array(got)
        got = numbers_of.reshape(()) if numbers_of is not None and ref.ndim == 0 else got
    elif got is None:
        return f"{what} is None: did you forget to return it?"
    hint = compare(got, ref, what, atol=atol, rtol=rtol)
    if hint is None:
        return None
    arr = as_array(got)
    if arr is None or arr.shape != ref.shape:
        return hint
    if not np.all(np.isfinite(arr)):
        said = nonfinite(arr) if callable(nonfinite) else nonfinite
        return said or (_generic(form, hint, "NaN or infinite values") if form else hint)

    def close(a: np.ndarray, b: np.ndarray) -> bool:
        return a.shape == b.shape and bool(np.allclose(a, b, atol=atol, rtol=rtol))

    outputs = ((text, out) for text, value in slips if (out := as_array(value)) is not None)
    found = first_slip(arr, ref, outputs, match or close) or (otherwise(arr) if otherwise else None)
    return found or (_generic(form, hint, "numbers") if form else hint)


def _generic(form: Form, where: str, what: str) -> Hint:
    """A wrong answer that no usual slip explains, in three steps: what it is, where it differs, what to compute."""
    revisit = f": {form.revisit}" if form.revisit else ""
    return Hint(f"{form.name} gives {what} that are not {form.result}, and none of the usual slips explains them"
                f"{revisit}", where, f"compute {form.formula or form.result}, and check it by hand on a short input")


def diagnose_behaviour(
    got: T, want: T, slips: Iterable[tuple[str | Hint, T]], otherwise: str | Hint
) -> str | Hint | None:
    """None if ``got == want``; else the hint of the first slip that behaves as ``got`` does, else ``otherwise``.

    For answers judged by what they do (the calls at which a callback stopped training), compared with ``==``.
    """
    if got == want:
        return None
    return first_slip(got, want, slips, lambda a, b: bool(a == b)) or otherwise
