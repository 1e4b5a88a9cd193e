"""The `party` family: cocktail-party worlds for domains/cocktail_party/process.ttl.

A generated folder holds only world.ttl, so it is a world-only input: load it
with the process file, e.g. `owlsplan plan worlds/party domains/cocktail_party/process.ttl`.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from decimal import Decimal
from pathlib import Path

from rdflib import RDF, Graph, Literal, Namespace

from compiler.errors import UsageError
from compiler.gen_turtle import (
    OP,
    add_composite,
    add_construct,
    add_perform,
    add_robot,
    new_graph,
    write_turtle,
)

CP = Namespace("http://owlsplan.org/domains/cocktail_party#")
PARTY_PROCESS = Path(__file__).resolve().parent.parent / "domains" / "cocktail_party" / "process.ttl"

MIN_GAP_M = 1.0  # locations closer than this would make navigation in the simulator fail
ARM_KIT = (("left_arm", "Arm"), ("right_arm", "Arm"), ("base", "Base"),
           ("kinect", "Kinect"), ("laser", "Laser"))
TRAY_KIT = (("tray", "Tray"), ("base", "Base"), ("kinect", "Kinect"), ("laser", "Laser"))
OTHER_KINDS = ("water", "juice")  # every order is planned as cola; these are the alternatives


@dataclass(frozen=True)
class PartySize:
    """How many of each thing a party with `guests` guests gets."""

    guests: int

    @property
    def full_storages(self) -> int:
        return max(2, math.ceil(self.guests / 3))

    @property
    def empty_storages(self) -> int:
        return max(1, math.ceil(self.guests / 4))

    @property
    def disposes(self) -> int:
        return max(1, math.ceil(self.guests / 6))

    @property
    def empties(self) -> int:
        return max(1, self.guests // 2)

    @property
    def full_drinks(self) -> int:
        """One cola per guest (the assumed order) plus some other kinds."""
        return self.guests + math.ceil(self.guests / 2)


# ---------------------------------------------------------------- layout ---
def room_size(guests: int) -> tuple[float, float]:
    """A 10 m x 8 m room for up to 4 guests; the area grows with the guests beyond."""
    scale = math.sqrt(max(1.0, guests / 4))
    return round(10.0 * scale, 1), round(8.0 * scale, 1)


def place_points(rng: random.Random, count: int, size: tuple[float, float]) -> list[tuple[float, float]]:
    """`count` points on a 0.1 m grid inside the room, pairwise at least MIN_GAP_M apart."""
    width, height = size
    points: list[tuple[float, float]] = []
    for _ in range(count * 1000):
        if len(points) == count:
            return points
        p = (round(rng.uniform(0.5, width - 0.5), 1), round(rng.uniform(0.5, height - 0.5), 1))
        if all(math.dist(p, q) >= MIN_GAP_M for q in points):
            points.append(p)
    raise UsageError(f"cannot place {count} locations {MIN_GAP_M} m apart in a {width} x {height} m room")


def location_names(size: PartySize) -> list[tuple[str, str]]:
    """(name, class) of every location, in a fixed order."""
    names = [("dock", "Dock")]
    for i in range(1, size.guests + 1):
        names += [(f"order_{i}", "OrderLocation"), (f"serve_{i}", "ServeLocation")]
    total_storage = size.full_storages + size.empty_storages
    names += [(f"storage_{i}", "StorageLocation") for i in range(1, total_storage + 1)]
    names += [(f"dispose_{i}", "DisposeLocation") for i in range(1, size.disposes + 1)]
    return names


# ----------------------------------------------------------------- world ---
def robot_names(count: int) -> list[str]:
    """AMIGO and PICO first, then robot_3, robot_4, ..."""
    return (["AMIGO", "PICO"] + [f"robot_{i}" for i in range(3, count + 1)])[:count]


def add_party_robot(g: Graph, name: str, arm: bool) -> None:
    """A robot at the dock: arm robots like AMIGO (slow), tray robots like PICO."""
    add_robot(g, CP, name, "dock", Decimal("0.5" if arm else "0.8"), ARM_KIT if arm else TRAY_KIT)


def add_locations(g: Graph, size: PartySize, rng: random.Random) -> list[str]:
    """Every location with random, reproducible coordinates; returns the storage names."""
    names = location_names(size)
    points = place_points(rng, len(names), room_size(size.guests))
    for (name, cls), (x, y) in zip(names, points, strict=True):
        g.add((CP[name], RDF.type, CP[cls]))
        g.add((CP[name], OP.x, Literal(Decimal(str(x)))))
        g.add((CP[name], OP.y, Literal(Decimal(str(y)))))
    return [n for n, c in names if c == "StorageLocation"]


def add_guests_and_drinks(g: Graph, size: PartySize, storages: list[str]) -> list[str]:
    """Guests at their order/serve locations, full drinks and empties; returns the empties."""
    for i in range(1, size.guests + 1):
        guest = CP[f"guest_{i}"]
        g.add((guest, RDF.type, CP.Guest))
        g.add((guest, CP.waitsAt, CP[f"order_{i}"]))
        g.add((guest, CP.sitsAt, CP[f"serve_{i}"]))
    full, empty = storages[: size.full_storages], storages[size.full_storages:]
    for i in range(size.full_drinks):
        kind = "cola" if i < size.guests else OTHER_KINDS[i % len(OTHER_KINDS)]
        drink = CP[f"drink_{i + 1}"]
        g.add((drink, RDF.type, CP.FullDrink))
        g.add((drink, CP.ofKind, CP[kind]))
        g.add((drink, OP.at, CP[full[i % len(full)]]))
    empties = [f"empty_{i}" for i in range(1, size.empties + 1)]
    for i, name in enumerate(empties):
        g.add((CP[name], RDF.type, CP.EmptyDrink))
        g.add((CP[name], OP.at, CP[empty[i % len(empty)]]))
    return empties


# ------------------------------------------------------- top-level goal ---
def add_party_goal(g: Graph, guests: int, empties: list[str]) -> None:
    """CocktailParty = Split-Join(ServeGuest per guest, Sequence(FindEmptyDrinks, cleanups))."""
    finds = [add_perform(g, CP, f"FindEmptyDrinks_{i}", "FindEmptyDrink", [("drink", e)])
             for i, e in enumerate(empties, 1)]
    add_composite(g, CP, "FindEmptyDrinks", "Find every empty drink of this world in parallel.",
                  add_construct(g, CP, "FindEmptyDrinks_all", "Split-Join", finds))
    cleanups = [add_perform(g, CP, f"CocktailParty_cleanup_{i}", "CleanupDrink", [("drink", e)])
                for i, e in enumerate(empties, 1)]
    clear = add_construct(g, CP, "CocktailParty_clear", "Sequence", [
        add_perform(g, CP, "CocktailParty_find", "FindEmptyDrinks"),
        add_construct(g, CP, "CocktailParty_cleanup", "Split-Join", cleanups)])
    serves = [add_perform(g, CP, f"CocktailParty_guest_{i}", "ServeGuest",
                          [("guest", f"guest_{i}"), ("order_location", f"order_{i}"),
                           ("serve_location", f"serve_{i}")])
              for i in range(1, guests + 1)]
    add_composite(g, CP, "CocktailParty", "Serve every guest and clear the empty drinks, all in parallel.",
                  add_construct(g, CP, "CocktailParty_all", "Split-Join", serves + [clear]))



def generate_party(robots: int, guests: int, seed: int) -> Graph:
    """A cocktail-party world with `robots` robots (arm and tray alternate) and `guests` guests."""
    if robots < 0 or guests < 1:
        raise UsageError(f"party needs robots >= 0 and guests >= 1 (got {robots}, {guests})")
    rng, size = random.Random(seed), PartySize(guests)
    g = new_graph(CP, f"http://owlsplan.org/worlds/party-{robots}-{guests}-{seed}",
                  f"Generated cocktail party: {robots} robots, {guests} guests, seed {seed}.")
    for i, name in enumerate(robot_names(robots)):
        add_party_robot(g, name, arm=i % 2 == 0)
    storages = add_locations(g, size, rng)
    empties = add_guests_and_drinks(g, size, storages)
    add_party_goal(g, guests, empties)
    return g


def write_party_family(out_dir: Path, seed: int, robots: int, guests: int) -> list[Path]:
    """Write out_dir/world.ttl; return it with the party's process file (the inputs to compile)."""
    return [write_turtle(generate_party(robots, guests, seed), Path(out_dir) / "world.ttl"), PARTY_PROCESS]
