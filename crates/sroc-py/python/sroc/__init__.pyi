from ._sroc import *  # noqa: F401,F403
from ._sroc import Controller, Robot

__version__: str

class Osc(Controller):
    NAME: str
    def __new__(cls, robot: Robot, **options: object) -> Osc: ...

class OscDls(Controller):
    NAME: str
    def __new__(cls, robot: Robot, **options: object) -> OscDls: ...

class SrOsc(Controller):
    NAME: str
    def __new__(cls, robot: Robot, **options: object) -> SrOsc: ...

class SrOscSvd(Controller):
    NAME: str
    def __new__(cls, robot: Robot, **options: object) -> SrOscSvd: ...

class SrRmrc(Controller):
    NAME: str
    def __new__(cls, robot: Robot, **options: object) -> SrRmrc: ...

class DlsRmrc(Controller):
    NAME: str
    def __new__(cls, robot: Robot, **options: object) -> DlsRmrc: ...

CONTROLLERS: dict[str, type[Controller]]
