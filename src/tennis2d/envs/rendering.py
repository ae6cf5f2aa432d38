"""Pictures of the scene with PyGame, in the style of the thesis's figures.

The court, the net, the ball, the rackets, the red target and a blue time bar along the top.
PyGame is imported on first use; a display (window) is opened only for ``render_mode="human"``
— ``"rgb_array"`` draws on an off-screen surface and needs no video driver.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from tennis2d.physics import CourtConfig, Physics
from tennis2d.tasks import Target

__all__ = ["Renderer", "check_render_mode"]

SKY = (236, 242, 248)
FLOOR = (70, 140, 80)
NET = (60, 60, 60)
BALL = (215, 230, 40)
BALL_EDGE = (120, 130, 20)
RACKETS = ((40, 70, 200), (200, 110, 30))
TARGET = (220, 30, 30)
TIME_BAR = (40, 110, 230)
LINE = (170, 130, 200)  # the racket's slide line (thesis Fig. 4.1's purple line)


def check_render_mode(render_mode: str | None, modes: list[str]) -> None:
    """Raise ``ValueError`` unless ``render_mode`` is None or one of ``modes``."""
    if render_mode is not None and render_mode not in modes:
        raise ValueError(f"render_mode must be one of {modes} or None, got {render_mode!r}")


class Renderer:
    """Draws :class:`Physics` worlds of one court; one renderer per environment."""

    def __init__(self, court: CourtConfig, render_mode: str, fps: int) -> None:
        self.render_mode = render_mode
        self.fps = fps
        self.width, self.height = int(court.width), int(court.height)
        self._pygame: Any = None
        self._surface: Any = None
        self._window: Any = None
        self._clock: Any = None

    def _init(self) -> None:
        if self.render_mode != "human":
            # Off-screen drawing needs no display: never let PyGame look for one.
            os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        import pygame

        self._pygame = pygame
        if self.render_mode == "human":
            pygame.display.init()
            pygame.display.set_caption("Tennis2D")
            self._window = pygame.display.set_mode((self.width, self.height))
            self._clock = pygame.time.Clock()
        self._surface = pygame.Surface((self.width, self.height))

    def _y(self, y: float) -> int:
        return round(self.height - y)  # the world is y-up, the screen y-down

    def draw(self, physics: Physics, target: Target | None, time_fraction: float) -> None:
        if self._pygame is None:
            self._init()
        pg, s, court = self._pygame, self._surface, physics.court
        s.fill(SKY)
        # The floor is y = 0, the picture's bottom edge; a band marks it.
        pg.draw.rect(s, FLOOR, (0, self.height - 6, self.width, 6))
        if target is not None:
            # Exactly the rectangle that success is judged against (tasks.Target), to the pixel.
            left = round(target.x - 0.5 * target.width)
            h = round(target.height)
            pg.draw.rect(s, TARGET, (left, self.height - h, round(target.width), h))
        for r in physics.rackets:
            pg.draw.line(s, LINE, (int(r.lo), self._y(r.y)), (int(r.hi), self._y(r.y)), 1)
        nx, nh, nt = court.net_x, court.net_height, court.net_half_thickness
        pg.draw.rect(s, NET, (int(nx - nt), self._y(nh), int(2 * nt), int(nh)))
        for i, _ in enumerate(physics.rackets):
            (x0, y0), (x1, y1) = physics.racket_segment(i)
            width = int(2 * court.racket_half_thickness)
            pg.draw.line(s, RACKETS[i], (x0, self._y(y0)), (x1, self._y(y1)), width)
            pg.draw.circle(s, (30, 30, 30), (int(x0), self._y(y0)), 4)
        b = physics.ball
        (bx, by), r = b.position, court.ball_radius
        centre = (round(bx), self._y(by))
        pg.draw.circle(s, BALL, centre, int(r))
        pg.draw.circle(s, BALL_EDGE, centre, int(r), 1)
        # A seam line shows the spin.
        a = b.angle
        pg.draw.line(
            s, BALL_EDGE, centre,
            (centre[0] + int(r * math.cos(a)), centre[1] - int(r * math.sin(a))), 1,
        )  # fmt: skip
        frac = min(max(time_fraction, 0.0), 1.0)
        pg.draw.rect(s, TIME_BAR, (0, 0, int(self.width * frac), 8))

    def render(self, physics: Physics, target: Target | None, time_fraction: float) -> Any:
        self.draw(physics, target, time_fraction)
        if self.render_mode == "human":
            pg = self._pygame
            pg.event.pump()
            self._window.blit(self._surface, (0, 0))
            pg.display.flip()
            self._clock.tick(self.fps)
            return None
        # surfarray gives (width, height, 3); transpose to the (height, width, 3) of an image.
        return np.ascontiguousarray(
            self._pygame.surfarray.pixels3d(self._surface).transpose(1, 0, 2)
        )

    def close(self) -> None:
        if self._pygame is not None and self._window is not None:
            self._pygame.display.quit()
        self._window = None
