"""The NASA Task Load Index (raw TLX) after each condition: six scales, entered and stored.

Each scale is rated 0–100 in steps of 5 (the paper form's 21 marks); the raw TLX is their
unweighted mean (Hart 2006, "NASA-TLX: 20 years later"). Performance runs from 0 = perfect
to 100 = failure, like the others (low = less load). A rating is entered in the terminal
(:func:`ask_terminal`) or in the window (:func:`ask_window`: ←/→ or the stick move the mark,
Enter or a gamepad button confirms, Esc stops) and stored as JSON next to the logs
(:func:`save_rating`). The form never names the condition.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from mpteleop.atomic import atomic_write

__all__ = [
    "SCALES",
    "QuestionnaireStopped",
    "TLXRating",
    "ask_terminal",
    "ask_window",
    "load_rating",
    "save_rating",
]

#: (key, name, question, low end, high end) of the six scales.
SCALES: tuple[tuple[str, str, str, str, str], ...] = (
    ("mental", "Mental demand", "How mentally demanding was the task?", "very low", "very high"),
    (
        "physical",
        "Physical demand",
        "How physically demanding was the task?",
        "very low",
        "very high",
    ),
    (
        "temporal",
        "Temporal demand",
        "How hurried or rushed was the pace of the task?",
        "very low",
        "very high",
    ),
    (
        "performance",
        "Performance",
        "How successful were you in accomplishing what you were asked to do?",
        "perfect",
        "failure",
    ),
    (
        "effort",
        "Effort",
        "How hard did you have to work to accomplish your level of performance?",
        "very low",
        "very high",
    ),
    (
        "frustration",
        "Frustration",
        "How insecure, discouraged, irritated, stressed and annoyed were you?",
        "very low",
        "very high",
    ),
)
KEYS = tuple(s[0] for s in SCALES)
STEP = 5


class QuestionnaireStopped(Exception):
    """The person stopped the questionnaire (Esc, end of input): ask again on resume."""


@dataclass(frozen=True)
class TLXRating:
    """One completed questionnaire.

    Attributes
    ----------
    participant, condition : str
    block : int
        The condition block it follows (from 1).
    scales : dict of str to int
        Rating per scale key (:data:`SCALES`), 0..100 in steps of 5.
    entry : {"window", "terminal"}
    time : str
        When it was entered (UTC, ISO 8601).
    """

    participant: str
    condition: str
    block: int
    scales: dict
    entry: str
    time: str

    def __post_init__(self) -> None:
        if set(self.scales) != set(KEYS):
            raise ValueError(f"a rating needs the scales {', '.join(KEYS)}")
        for k, v in self.scales.items():
            if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 100 or v % STEP:
                raise ValueError(f"{k}: a rating is 0..100 in steps of {STEP}, got {v!r}")

    @property
    def raw_tlx(self) -> float:
        """The unweighted mean of the six scales."""
        return sum(self.scales.values()) / len(self.scales)

    def to_dict(self) -> dict[str, Any]:
        """As stored (with ``raw_tlx``)."""
        return {**asdict(self), "raw_tlx": self.raw_tlx}


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def save_rating(rating: TLXRating, path: str | os.PathLike) -> Path:
    """Write ``rating`` as JSON (atomically); returns the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(p) as f:
        f.write(json.dumps(rating.to_dict(), indent=1))
    return p


def load_rating(path: str | os.PathLike) -> TLXRating:
    """Read a stored rating; ``ValueError`` naming the file if it is not one."""
    try:
        data = json.loads(Path(path).read_text())
        data.pop("raw_tlx", None)
        return TLXRating(**data)
    except (OSError, ValueError, TypeError) as exc:
        raise ValueError(f"{path}: not a questionnaire record: {exc}") from None


def _rating(participant, condition, block, scales, entry) -> TLXRating:
    return TLXRating(participant, condition, int(block), dict(scales), entry, _now())


def ask_terminal(
    participant: str,
    condition: str,
    block: int,
    *,
    read: Callable[[str], str] | None = None,
    write: Callable[[str], Any] = print,
) -> TLXRating:
    """Ask the six scales in the terminal; a bad answer is asked again.

    ``read`` (default :func:`input`) reads an answer after a prompt, ``write`` prints.

    Raises
    ------
    QuestionnaireStopped
        At the end of the input (Ctrl-D) or on ``q``.
    """
    read = input if read is None else read
    write("Workload questionnaire (NASA-TLX): rate the trials you just flew, 0 to 100.")
    scales: dict[str, int] = {}
    for key, name, question, low, high in SCALES:
        while key not in scales:
            try:
                text = read(f"{name} - {question} (0 = {low}, 100 = {high}): ").strip()
            except EOFError:
                raise QuestionnaireStopped("the questionnaire was not finished") from None
            if text.lower() in ("q", "quit"):
                raise QuestionnaireStopped("the questionnaire was stopped")
            try:
                value = int(text)
            except ValueError:
                value = -1
            if not 0 <= value <= 100:
                write("  please type a whole number from 0 to 100")
                continue
            scales[key] = STEP * round(value / STEP)
    return _rating(participant, condition, block, scales, "terminal")


def ask_window(
    participant: str,
    condition: str,
    block: int,
    device=None,
    size: tuple[int, int] = (1280, 720),
    timeout: float | None = None,
) -> TLXRating:
    """Ask the six scales in the window: one scale a screen, the mark starts at 50.

    ←/→ (or the stick, one step per push) move the mark by 5, Enter, Space or a gamepad
    button confirms, Esc, Q or closing the window stops.

    Raises
    ------
    QuestionnaireStopped
        If stopped, or after ``timeout`` s per scale (None: no limit).
    """
    import time

    from mpteleop.app.window import open_screen

    pg, screen = open_screen(size)
    font, small = pg.font.Font(None, 36), pg.font.Font(None, 26)
    clock = pg.time.Clock()
    scales: dict[str, int] = {}
    value, t0, stick_armed = 50, time.perf_counter(), True
    while len(scales) < len(SCALES):
        if timeout is not None and time.perf_counter() - t0 > timeout:
            raise QuestionnaireStopped("the questionnaire timed out")
        events = pg.event.get()
        handle = getattr(device, "handle_events", None)
        if handle is not None:
            handle(events)
        for ev in events:  # every event counts: typed ahead, they answer the next scales
            if len(scales) == len(SCALES):
                break
            if ev.type == pg.QUIT or (ev.type == pg.KEYDOWN and ev.key in (pg.K_ESCAPE, pg.K_q)):
                raise QuestionnaireStopped("the questionnaire was stopped")
            if ev.type == pg.KEYDOWN and ev.key in (pg.K_LEFT, pg.K_RIGHT):
                value += STEP if ev.key == pg.K_RIGHT else -STEP
            elif ev.type == pg.JOYAXISMOTION and ev.axis == 0:
                if abs(ev.value) > 0.6 and stick_armed:  # one step per push
                    value += STEP if ev.value > 0 else -STEP
                    stick_armed = False
                elif abs(ev.value) < 0.3:
                    stick_armed = True
            elif (ev.type == pg.KEYDOWN and ev.key in (pg.K_RETURN, pg.K_KP_ENTER, pg.K_SPACE)) or (
                ev.type == pg.JOYBUTTONDOWN
            ):
                scales[SCALES[len(scales)][0]] = value
                value, t0 = 50, time.perf_counter()
            value = min(max(value, 0), 100)
        if len(scales) < len(SCALES):
            _, name, question, low, high = SCALES[len(scales)]
            _draw_scale(pg, screen, font, small, len(scales), name, question, low, high, value)
            pg.display.flip()
            clock.tick(30)
    return _rating(participant, condition, block, scales, "window")


def _draw_scale(pg, screen, font, small, i, name, question, low, high, value) -> None:
    w, h = screen.get_width(), screen.get_height()
    screen.fill((24, 26, 30))
    text = (225, 228, 235)
    lines = [(f"Workload ({i + 1} of {len(SCALES)}): {name}", font), (question, small)]
    y = h // 5
    for line, f in lines:
        img = f.render(line, True, text)
        screen.blit(img, ((w - img.get_width()) // 2, y))
        y += 48
    x0, x1, yb = w // 6, 5 * w // 6, h // 2 + 20
    pg.draw.line(screen, (120, 124, 138), (x0, yb), (x1, yb), 3)
    for k in range(21):
        x = x0 + (x1 - x0) * k / 20
        pg.draw.line(screen, (120, 124, 138), (x, yb - (14 if k % 2 == 0 else 8)), (x, yb), 2)
    xm = x0 + (x1 - x0) * value / 100
    pg.draw.circle(screen, (235, 64, 52), (xm, yb), 10)
    for label, x in ((low, x0), (high, x1)):
        img = small.render(label, True, text)
        screen.blit(img, (x - img.get_width() // 2, yb + 24))
    hint = small.render(
        f"{value}   <- / -> to move, Enter or a button to confirm", True, (180, 184, 196)
    )
    screen.blit(hint, ((w - hint.get_width()) // 2, yb + 80))
