"""Clusters measured from pictures, as the paper's experimenters measured them: from what a camera sees.

``find_seeds`` takes a top-view RGB image, rendered (``mjsim.render``, view "top") or a photograph of a real
arena taken from straight above, and a projection from pixels to the arena (``PinholeCamera`` from the
renderer, or ``PlanScale`` for a photograph whose scale is given). It finds the seeds with OpenCV:

1. seed pixels by colour (wood: hue 15 to 70 degrees, saturated enough, bright enough), inside the arena;
2. the robots' grippers by colour (the fingers dark red, the arm anodised blue): a seed that touches one in
   the picture is *at a gripper*, in its fingers' grasp or under its arm. A picture read alone leaves it
   out; a tracker (``SeedTracker``) asks two things of it. Does its top show lit from above
   (``Sighting.top_lit``)? A seed standing on the floor turns its flat top to the light, a seed the arm
   holds up turns its shaded side. Is its gripper raised (``Sighting.raised``)? A raised arm turns its
   fingers' faces to the camera along the seed they hold; a lowered arm's fingers hang under its bar, about
   a seed that still stands on the floor (in the grasp before a lift, or just set down) with its top in
   the bar's shadow. At a gripper a seed an arm covers in part is found too, as a *piece* (too little of it
   shows to find its core: step 3), the lit pieces an arm cuts its top into taken together;
3. each blob of seed pixels is split into seeds by the peaks of its distance transform (its local maxima
   at least ``CORE`` of a seed's radius from the blob's edge): touching seeds share a blob but not a peak,
   while peaks joined by a crest that stays high are one seed. A single peak is a standing seed seen from
   above (a disc), a ridge a seed lying on its side (a bar). Each seed owns the blob's pixels nearer its
   peaks than any other's (within a radius), and step 2 looks at those only: a seed on the floor that
   touches one held in a gripper is not taken for it;
4. each peak's centroid is taken back to the arena through the projection, at the height of the seed's top
   as seen (25 mm standing, 16 mm lying), which is its centre's x and y.

``measure`` then applies the cluster rule of ``mjsim.clusters`` to the centres found. Seeds the camera
cannot see (under a robot's arm, between its fingers) are not found: that is what a camera measures.
``SeedTracker`` follows the seeds from picture to picture, as an experimenter watching a video counts them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mjsim.clusters import DEFAULT_CLUSTER_DISTANCE, cluster_labels

CORE = 0.5  # of a seed's radius: a core is the part of a blob at least this far inside it
RIDGE = 0.9  # of the lower peak: a crest this high all the way between two peaks makes them one seed
SEED_HUE_DEG = (15.0, 70.0)  # wood, from its shaded sides to its top lit from above
SEED_MIN_SATURATION = 0.2  # the floor and the walls are grey: under 0.1
SEED_MIN_VALUE = 0.2
PAD_HUE_DEG = 12.0  # below it (or above 360 minus it), saturated and dark: a finger pad
PAD_MIN_SATURATION = 0.5
ARM_HUE_DEG = (200.0, 240.0)  # the arm's anodised blue
ARM_MIN_SATURATION = 0.35
TOUCH_PX = 2  # a seed this close (pixels) to a gripper in the picture touches it
LYING_ELONGATION = 3.0  # a core this much longer than wide is a seed lying on its side (its ridge is 9 mm long)
STANDING_TOP, LYING_TOP = 0.025, 0.016  # m: the height of the top a camera above sees
PIECE = 0.15  # of a seed's disc: the least of a seed an arm may leave in sight at a gripper and it still be found
SPECK = 0.03  # of a seed's disc: wood smaller than this is no seed, nor a piece of one
TOP_LIT_VALUE, TOP_LIT_SHARE = 0.85, 0.6  # a top lit from above: this share of a seed's wood at least this bright
RAISED_FINGERS = 0.3  # of a seed's disc: this much finger near a seed at a gripper, its arm is raised
RAISED_REACH = 2.5  # seed radii: "near" is within the square this many radii about the seed, each way


@dataclass(frozen=True)
class PlanScale:
    """A photograph taken from straight above: ``metres_per_pixel``, and the pixel (column, row) over the
    arena's centre. x grows to the image's right, y to its top."""

    metres_per_pixel: float
    centre_pixel: tuple[float, float]

    def to_plane(self, pixels: np.ndarray, z: float | np.ndarray = 0.0) -> np.ndarray:
        pixels = np.asarray(pixels, float).reshape(-1, 2)
        x = (pixels[:, 0] - self.centre_pixel[0]) * self.metres_per_pixel
        y = -(pixels[:, 1] - self.centre_pixel[1]) * self.metres_per_pixel
        return np.column_stack([x, y, np.broadcast_to(np.asarray(z, float), x.shape)])

    def project(self, points: np.ndarray) -> np.ndarray:
        points = np.asarray(points, float).reshape(-1, 3)
        return np.column_stack([self.centre_pixel[0] + points[:, 0] / self.metres_per_pixel,
                                self.centre_pixel[1] - points[:, 1] / self.metres_per_pixel])


@dataclass(frozen=True)
class Seed:
    """A seed found: its centre (m, in the arena's frame), whether it lies, and its core's pixel centroid."""

    x: float
    y: float
    lying: bool
    pixel: tuple[float, float]


@dataclass(frozen=True)
class Seen:
    """What ``measure`` or ``SeedTracker`` found: the seeds, their clusters' labels, and the seeds left out in
    grippers."""

    seeds: list[Seed]
    labels: np.ndarray
    in_grippers: int
    remembered: int = 0  # of ``seeds``, by ``SeedTracker``: not seen in this frame, counted where last seen

    @property
    def n_clusters(self) -> int:
        return int(len(np.unique(self.labels))) if len(self.labels) else 0

    @property
    def mean_cluster_size(self) -> float:
        return len(self.seeds) / self.n_clusters if self.n_clusters else float("nan")


@dataclass(frozen=True)
class Sighting:
    """A seed as one picture shows it (``detect_seeds``): the seed, whether it touches a gripper in the
    picture, whether its top shows lit from above (most of its wood at least ``TOP_LIT_VALUE`` bright: a seed
    standing on the floor; one held up shows its shaded side), whether it is a piece (a seed at a gripper
    that an arm or a finger covers so that no core of it shows), and, at a gripper, whether that gripper is
    raised (at least ``RAISED_FINGERS`` of a seed's disc of finger pixels near it: a raised arm shows its
    fingers' faces along the seed it holds, a lowered one hides them under its bar)."""

    seed: Seed
    at_gripper: bool
    top_lit: bool
    piece: bool = False
    raised: bool = False

    @property
    def held_up(self) -> bool:
        """Whether the seed is held up in a gripper: at one raised, its top not lit."""
        return self.at_gripper and self.raised and not self.top_lit


def _hsv(image: np.ndarray):
    import cv2

    hsv = cv2.cvtColor(np.ascontiguousarray(image[..., :3]), cv2.COLOR_RGB2HSV_FULL).astype(float)
    return hsv[..., 0] * 360.0 / 256.0, hsv[..., 1] / 255.0, hsv[..., 2] / 255.0


def seed_pixels(hue: np.ndarray, saturation: np.ndarray, value: np.ndarray) -> np.ndarray:
    """The seeds' wood, from the pixels' hue (degrees), saturation and value."""
    return ((hue >= SEED_HUE_DEG[0]) & (hue <= SEED_HUE_DEG[1]) & (saturation >= SEED_MIN_SATURATION)
            & (value >= SEED_MIN_VALUE))


def finger_pixels(hue: np.ndarray, saturation: np.ndarray, value: np.ndarray) -> np.ndarray:
    """The robots' fingers (dark red), from the pixels' hue (degrees), saturation and value."""
    return (((hue <= PAD_HUE_DEG) | (hue >= 360 - PAD_HUE_DEG)) & (saturation >= PAD_MIN_SATURATION)
            & (value >= 0.1) & (value <= 0.75))


def arm_pixels(hue: np.ndarray, saturation: np.ndarray, value: np.ndarray) -> np.ndarray:
    """The robots' gripper arms (anodised blue), from the pixels' hue (degrees), saturation and value."""
    return (hue >= ARM_HUE_DEG[0]) & (hue <= ARM_HUE_DEG[1]) & (saturation >= ARM_MIN_SATURATION) & (value >= 0.15)


def touching(mask: np.ndarray) -> np.ndarray:
    """The pixels within ``TOUCH_PX`` of ``mask``'s (a gripper's, say): what touches it in the picture."""
    import cv2

    return cv2.dilate(mask.astype(np.uint8), np.ones((3, 3), np.uint8), iterations=TOUCH_PX) > 0


def arena_pixels(shape: tuple[int, int], projection, half_side: float) -> np.ndarray:
    """The pixels that show the arena's floor inside its walls (lines stay lines through a pinhole, so the
    arena is the polygon of its projected corners)."""
    import cv2

    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) * half_side
    pixels = projection.project(np.column_stack([corners, np.zeros(4)]))
    mask = np.zeros(shape, np.uint8)
    cv2.fillPoly(mask, [np.round(pixels).astype(np.int32)], 1)
    return mask.astype(bool)


def find_seeds(image: np.ndarray, projection, half_side: float, seed_radius: float = 0.008
               ) -> tuple[list[Seed], int]:
    """The seeds in a top view (see the module's docstring), and how many were left out in grippers.

    Args:
      image: RGB (height, width, 3).
      projection: ``mjsim.render.PinholeCamera`` or ``PlanScale``: pixels to the arena and back.
      half_side: half the arena's inner side, m; what lies outside is not looked at.
      seed_radius: m.
    """
    found = [s for s in detect_seeds(image, projection, half_side, seed_radius) if not s.piece]
    return [s.seed for s in found if not s.at_gripper], sum(s.at_gripper for s in found)


def detect_seeds(image: np.ndarray, projection, half_side: float, seed_radius: float = 0.008
                 ) -> list[Sighting]:
    """Every seed a top view shows (``find_seeds``' arguments), with what the picture tells of it: whether
    it touches a gripper, whether its top shows lit, whether only a piece of it shows, whether its gripper is
    raised (``Sighting``)."""
    import cv2

    height, width = image.shape[:2]
    hue, saturation, value = _hsv(image)
    wood = seed_pixels(hue, saturation, value) & arena_pixels((height, width), projection, half_side)
    fingers = finger_pixels(hue, saturation, value)
    near_gripper = touching(fingers | arm_pixels(hue, saturation, value))
    radius_px = _radius_px(projection, seed_radius)
    count, blobs, stats, _ = cv2.connectedComponentsWithStats(wood.astype(np.uint8), connectivity=8)
    disc = math.pi * radius_px ** 2
    found, pieces = [], []
    for b in range(1, count):
        x, y, w, h, area = stats[b]
        if area < SPECK * disc:
            continue
        x0, y0 = max(0, x - TOUCH_PX - 1), max(0, y - TOUCH_PX - 1)
        x1, y1 = min(width, x + w + TOUCH_PX + 1), min(height, y + h + TOUCH_PX + 1)
        blob = (blobs[y0:y1, x0:x1] == b).astype(np.uint8)
        near, bright = near_gripper[y0:y1, x0:x1], value[y0:y1, x0:x1] >= TOP_LIT_VALUE
        cores = _peaks(blob, radius_px) if area >= CORE * radius_px ** 2 else []
        if not cores:
            if np.count_nonzero(blob.astype(bool) & near) >= 3:  # a piece of a seed an arm covers
                ys, xs = np.nonzero(blob)
                pieces.append(_Piece(len(xs), xs.sum() + x0 * len(xs), ys.sum() + y0 * len(xs),
                                     np.count_nonzero(bright[ys, xs])))
            continue
        for core, region in zip(cores, _seed_regions(blob, cores, radius_px)):
            ys, xs = np.nonzero(core)
            lying = _elongation(xs, ys) >= LYING_ELONGATION
            u, v = xs.mean() + x0, ys.mean() + y0
            at_gripper = np.count_nonzero(region & near) >= 3  # in a grasp, or under an arm
            top_lit = np.mean(bright[region]) >= TOP_LIT_SHARE
            point = projection.to_plane(np.array([[u, v]]), LYING_TOP if lying else STANDING_TOP)[0]
            seed = Seed(float(point[0]), float(point[1]), bool(lying), (float(u), float(v)))
            raised = bool(at_gripper) and _raised(fingers, (u, v), radius_px)
            found.append(Sighting(seed, bool(at_gripper), bool(top_lit), raised=raised))
    lit = [piece.bright >= TOP_LIT_SHARE * piece.pixels for piece in pieces]
    for top_lit in (True, False):  # a seed's top cut in two by an arm; its shaded side is no part of its top
        for piece in _joined([p for p, is_lit in zip(pieces, lit) if is_lit == top_lit], 2 * radius_px):
            if piece.pixels >= PIECE * disc:
                u, v = piece.centroid
                point = projection.to_plane(np.array([[u, v]]), STANDING_TOP)[0]
                seed = Seed(float(point[0]), float(point[1]), False, (float(u), float(v)))
                found.append(Sighting(seed, True, top_lit, piece=True, raised=_raised(fingers, (u, v), radius_px)))
    return found


@dataclass(frozen=True)
class _Piece:
    """Wood at a gripper with no core: its pixels, the sums of their columns and rows, how many are bright."""

    pixels: int
    u: float
    v: float
    bright: int

    @property
    def centroid(self) -> np.ndarray:
        return np.array([self.u, self.v]) / self.pixels


def _joined(pieces: list[_Piece], reach: float) -> list[_Piece]:
    """``pieces`` with any two whose centroids are within ``reach`` pixels of each other made one, until no
    two are: the pieces an arm cuts one seed into, on either side of it."""
    joined = list(pieces)
    while True:
        pair = next(((i, j) for i in range(len(joined)) for j in range(i + 1, len(joined))
                     if math.hypot(*(joined[i].centroid - joined[j].centroid)) <= reach), None)
        if pair is None:
            return joined
        i, j = pair
        a, b = joined[i], joined.pop(j)
        joined[i] = _Piece(a.pixels + b.pixels, a.u + b.u, a.v + b.v, a.bright + b.bright)


def _raised(fingers: np.ndarray, pixel: tuple[float, float], radius_px: float) -> bool:
    """Whether the gripper at a seed seen at ``pixel`` is raised: ``RAISED_FINGERS`` of a seed's disc of
    finger pixels (mask ``fingers``) in the square ``RAISED_REACH`` radii about it, each way."""
    reach = int(RAISED_REACH * radius_px)
    u, v = int(pixel[0]), int(pixel[1])
    window = fingers[max(0, v - reach):v + reach, max(0, u - reach):u + reach]
    return bool(np.count_nonzero(window) >= RAISED_FINGERS * math.pi * radius_px ** 2)


def _radius_px(projection, seed_radius: float) -> float:
    """A seed's radius in the picture, at the arena's centre and the height of a standing seed's top."""
    centre = projection.project(np.array([[0.0, 0.0, STANDING_TOP]]))[0]
    edge = projection.project(np.array([[seed_radius, 0.0, STANDING_TOP]]))[0]
    return float(math.hypot(*(edge - centre)))


def _peaks(blob: np.ndarray, radius_px: float) -> list[np.ndarray]:
    """The seeds of a blob: the groups of its distance transform's local maxima at least ``CORE`` of a
    radius inside it. A standing seed seen from above has one peak, a lying seed one ridge; seeds that touch
    or overlap in the view (one leaning on another) have one each, while their centres are a radius apart.
    Two groups joined by a crest that stays high all the way (``RIDGE`` of the lower peak) are one seed: a
    lying seed's ridge broken where a neighbour touches it."""
    import cv2

    distance = cv2.distanceTransform(blob, cv2.DIST_L2, 5)
    size = max(3, int(round(1.2 * radius_px)) | 1)
    crest = (distance >= cv2.dilate(distance, np.ones((size, size), np.float32)) - 0.5) \
        & (distance >= CORE * radius_px)
    joined = cv2.dilate(crest.astype(np.uint8), np.ones((3, 3), np.uint8), iterations=max(1, int(0.25 * radius_px)))
    count, groups = cv2.connectedComponents(joined, connectivity=8)
    return _join_ridges([(groups == k) & crest for k in range(1, count)], distance, radius_px)


def _join_ridges(cores: list[np.ndarray], distance: np.ndarray, radius_px: float) -> list[np.ndarray]:
    """``cores`` with any two whose peaks are within a diameter, and joined by a crest that stays at least
    ``RIDGE`` of the lower peak all the way, merged into one."""
    tops = []
    for core in cores:
        ys, xs = np.nonzero(core)
        best = int(np.argmax(distance[ys, xs]))
        tops.append((xs[best], ys[best], distance[ys[best], xs[best]]))
    group = list(range(len(cores)))  # each core's seed, named by one of its cores
    for i in range(len(cores)):
        for j in range(i + 1, len(cores)):
            (xi, yi, di), (xj, yj, dj) = tops[i], tops[j]
            length = math.hypot(xj - xi, yj - yi)
            if length > 2 * radius_px or group[i] == group[j]:
                continue
            steps = np.linspace(0.0, 1.0, max(2, int(length) + 1))
            rows = np.round(yi + steps * (yj - yi)).astype(int)
            columns = np.round(xi + steps * (xj - xi)).astype(int)
            if distance[rows, columns].min() >= RIDGE * min(di, dj):
                old = group[j]
                group = [group[i] if g == old else g for g in group]
    return [np.logical_or.reduce([core for core, g in zip(cores, group) if g == seed]) for seed in dict.fromkeys(group)]


def _elongation(xs: np.ndarray, ys: np.ndarray) -> float:
    if len(xs) < 3:
        return 1.0
    cov = np.cov(np.vstack([xs, ys]).astype(float))
    eigen = np.sort(np.linalg.eigvalsh(cov))
    return float(math.sqrt(max(eigen[1], 1e-9) / max(eigen[0], 0.25)))


def _seed_regions(blob: np.ndarray, cores: list[np.ndarray], radius_px: float) -> list[np.ndarray]:
    """Each seed's own pixels: those of the blob nearer its core than any other's, and within a radius of it
    (a seed that touches another, or one held up above it, keeps to its own pixels)."""
    import cv2

    marks = np.zeros(blob.shape, np.int32)
    for k, core in enumerate(cores, start=1):
        marks[core] = k
    distance, nearest = cv2.distanceTransformWithLabels((marks == 0).astype(np.uint8), cv2.DIST_L2, 5,
                                                        labelType=cv2.DIST_LABEL_PIXEL)
    # each label is one zero pixel of the input, that is one core pixel: back to the core it belongs to
    core_of_label = np.zeros(int(nearest.max()) + 1, np.int32)
    ys, xs = np.nonzero(marks)
    core_of_label[nearest[ys, xs]] = marks[ys, xs]
    owner = core_of_label[nearest]
    return [(owner == k) & (blob > 0) & (distance <= radius_px) for k in range(1, len(cores) + 1)]


def measure(image: np.ndarray, projection, half_side: float, distance: float = DEFAULT_CLUSTER_DISTANCE,
            seed_radius: float = 0.008) -> Seen:
    """The seeds in a top view and their clusters by ``mjsim.clusters``' rule (centres within ``distance``)."""
    seeds, in_grippers = find_seeds(image, projection, half_side, seed_radius)
    xy = np.array([[s.x, s.y] for s in seeds]).reshape(-1, 2)
    labels = cluster_labels(xy, distance) if len(seeds) else np.zeros(0, int)
    return Seen(seeds, labels, in_grippers)


FOLLOW = 2.0  # seed radii: a seed seen this near where one was last seen is that one
STILL = 1.0  # seed radii: a seed at a gripper this near where one lay still lies there, in a grasp or under an arm
SAME_PLACE = 1.5  # seed radii: no two seeds on the floor have their centres this near (two a seed's radius apart)
IN_ITS_PLACE = 1.0  # seed radii: a seed seen with its centre this near where one was last seen covers that place
SAME_SEED_SHADED = 2.0  # seed radii: a shaded sighting at a lowered gripper this near a seed counted is part of it
FLOOR_TOLERANCE = 20  # levels of 255 in each channel from the floor's colour: a pixel that shows bare floor
EMPTY_SHARE = 0.5  # of a seed's disc showing bare floor where a seed was last seen: it is gone from there


class SeedTracker:
    """Seeds followed across the frames of one arena, as an experimenter watching a video counts them.

    In each frame the seeds on the floor are all those seen but the ones held up (``Sighting.held_up``: at a
    raised gripper, the top not lit), a piece of one included: those clear of any gripper, those at a
    gripper whose top shows lit from above (standing in a grasp, or just set down under an arm), and those
    at a lowered gripper whose top the bar shades (in the grasp before a lift, or set down with the fingers
    still shut). Two sightings in the same place (``SAME_PLACE``; ``SAME_SEED_SHADED`` for a shaded one,
    which may be the shaded half of a top the bar cuts in two) are one seed, the one clear of any gripper
    kept first. A seed counted in the last frame is followed to this one: the seed seen nearest where it
    was (within ``FOLLOW`` radii) is the same one. A seed not seen again is still counted where it was last
    seen while something covers that place (a robot's body or arm); it is dropped when the place is seen
    empty (at least ``EMPTY_SHARE`` of its disc shows the floor's colour: taken away, or pushed from there),
    when a seed seen in this frame stands in its place (its centre within ``IN_ITS_PLACE`` radii: one seen
    beside the place leaves it covered), or when it is seen carried: a seed held up counts only where a seed
    lay (within ``STILL`` radii), for a robot that tilts one in its grasp, and one seen anywhere else is
    carried.

    Given how many seeds the arena holds (``seeds``, as the experimenter who laid them out knows), it never
    counts more on the floor and carried than that: where it would, the seeds remembered nearest a seed seen
    carried are dropped first (a robot that takes a seed covers the place where it lay).

    Args:
      half_side: half the arena's inner side, m.
      distance: the cluster rule's distance (``mjsim.clusters``), m.
      seed_radius: m.
      seeds: the number of seeds in the arena, or None where it is not known.
    """

    def __init__(self, half_side: float, distance: float = DEFAULT_CLUSTER_DISTANCE, seed_radius: float = 0.008,
                 seeds: int | None = None):
        if seeds is not None and (isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 0):
            raise ValueError(f"seeds must be a whole number of 0 or more, or None, not {seeds!r}")
        self.half_side, self.distance, self.seed_radius, self.total = half_side, distance, seed_radius, seeds
        self.seeds: list[Seed] = []  # counted on the floor

    def update(self, image: np.ndarray, projection) -> Seen:
        """The seeds counted after the frame ``image`` (RGB, seen through ``projection``), and their clusters;
        ``Seen.remembered`` of them were not seen in it."""
        found = detect_seeds(image, projection, self.half_side, self.seed_radius)
        same_place = SAME_PLACE * self.seed_radius
        on_floor: list[Seed] = []
        # a seed clear of any gripper first, then one at a gripper, then a piece: the surer sighting keeps its place
        for sighting in sorted(found, key=lambda s: (s.piece, s.at_gripper)):
            shaded = sighting.at_gripper and not sighting.top_lit  # not held up: at a lowered gripper, under its bar
            gap = SAME_SEED_SHADED * self.seed_radius if shaded else same_place
            if not sighting.held_up and _clear_of(sighting.seed, on_floor, gap):
                on_floor.append(sighting.seed)
        held = [s.seed for s in found if s.held_up and not s.piece]  # a piece of a seed held up tells nothing
        lost = _unpaired(self.seeds, on_floor, FOLLOW * self.seed_radius)
        pairs = _pairs(lost, held, STILL * self.seed_radius)
        still = [lost[i] for i, _ in pairs]
        unseen = [seed for i, seed in enumerate(lost) if i not in dict(pairs)]
        held = [seed for j, seed in enumerate(held) if j not in {j for _, j in pairs}]
        seen = on_floor + still
        remembered = [seed for seed, gone in zip(unseen, self._seen_empty(image, projection, unseen))
                      if not gone and _clear_of(seed, seen, IN_ITS_PLACE * self.seed_radius)]
        excess = 0 if self.total is None else len(seen) + len(remembered) + len(held) - self.total
        if excess > 0:
            remembered.sort(key=lambda seed: min((math.hypot(seed.x - h.x, seed.y - h.y) for h in held),
                                                 default=0.0))
            remembered = remembered[excess:]
        counted = self.seeds = seen + remembered
        xy = np.array([[s.x, s.y] for s in counted]).reshape(-1, 2)
        labels = cluster_labels(xy, self.distance) if len(counted) else np.zeros(0, int)
        return Seen(counted, labels, in_grippers=len(held), remembered=len(remembered) + len(still))

    def _seen_empty(self, image: np.ndarray, projection, seeds: list[Seed]) -> list[bool]:
        """Whether the floor shows where each of ``seeds`` was last seen."""
        if not seeds:
            return []
        height, width = image.shape[:2]
        arena = arena_pixels((height, width), projection, self.half_side)
        floor = np.median(image[::8, ::8, :3][arena[::8, ::8]].reshape(-1, 3), axis=0)
        radius_px = _radius_px(projection, self.seed_radius)
        r = int(math.ceil(radius_px))
        offsets = np.array([(dx, dy) for dy in range(-r, r + 1) for dx in range(-r, r + 1)
                            if dx * dx + dy * dy <= radius_px * radius_px])
        empty = []
        for seed in seeds:
            u, v = projection.project(np.array([[seed.x, seed.y, LYING_TOP if seed.lying else STANDING_TOP]]))[0]
            columns = np.clip(np.round(u).astype(int) + offsets[:, 0], 0, width - 1)
            rows = np.clip(np.round(v).astype(int) + offsets[:, 1], 0, height - 1)
            bare = np.all(np.abs(image[rows, columns, :3].astype(float) - floor) <= FLOOR_TOLERANCE, axis=1)
            empty.append(bool(np.mean(bare) >= EMPTY_SHARE))
        return empty


def _pairs(last: list[Seed], now: list[Seed], gate: float) -> list[tuple[int, int]]:
    """Pairs (i, j) of a seed of ``last`` and one of ``now`` within ``gate`` (m) of each other, nearest
    first, each seed in one pair at most."""
    gaps = sorted((math.hypot(a.x - b.x, a.y - b.y), i, j) for i, a in enumerate(last) for j, b in enumerate(now))
    pairs, used_last, used_now = [], set(), set()
    for gap, i, j in gaps:
        if gap > gate:
            break
        if i not in used_last and j not in used_now:
            pairs.append((i, j))
            used_last.add(i)
            used_now.add(j)
    return pairs


def _clear_of(seed: Seed, others: list[Seed], gap: float) -> bool:
    """Whether ``seed`` is more than ``gap`` (m) from each of ``others``."""
    return all(math.hypot(seed.x - o.x, seed.y - o.y) > gap for o in others)


def _unpaired(last: list[Seed], now: list[Seed], gate: float) -> list[Seed]:
    """The seeds of ``last`` that no seed of ``now`` pairs with (``_pairs``)."""
    paired = {i for i, _ in _pairs(last, now, gate)}
    return [seed for i, seed in enumerate(last) if i not in paired]
