"""One mechanism for every GUI control: what it accepts, what applies it, what a refusal shows.

A page's widgets are not the only way in: any websocket client can send viser's
``GuiUpdateMessage(uuid, updates)`` with any property and any value (NaN, inf, a 1 MB string, a
list, a choice not offered). viser 1.1.1's ``GuiApi._handle_gui_updates`` stores the value cast
to the current value's type (``float("abc")`` raises inside an asyncio task: "Task exception
was never retrieved"), broadcasts it to every other page and then runs the callbacks.

:class:`Controls` therefore checks in two places, with the same :mod:`.accepts` declarations:

1. :meth:`Controls.install` puts a guard in front of ``_handle_gui_updates`` (of the server's
   GUI and of each page's own GUI): an update other than ``{"value": ...}``, or a value its
   control does not accept, never reaches viser's state, the other pages or a callback. The
   page that sent it gets one notification (naming the control, the value as :func:`.shown`
   may quote it, and what is accepted) and the value in force again. A value accepted goes on
   in the handle's own type, so viser's cast cannot fail.
2. :meth:`Controls.bind` runs a control's ``apply`` on a page's update after checking the value
   again (nothing reaches the session unchecked, whatever called the handler); a refusal of the
   session (``ParaservoError``: e.g. an unusable desired pose) is shown the same way, and the
   control is set back to the value in force for every page.

A control that is not bound is still checked: its kind of widget gives what it accepts
(:func:`inferred`: a slider its min/max, a dropdown its options, a button a click). A control
refused again before its notification closed replaces that notification (typing a refused value
key by key never stacks them).
"""

from __future__ import annotations

import asyncio
import logging
import re
import threading
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import viser
from viser._messages import (
    FileTransferPart,
    FileTransferPartAck,
    FileTransferStartUpload,
    GuiUpdateMessage,
    RemoveNotificationMessage,
)

from ..errors import ParaservoError
from .accepts import Accepts, Choice, Fixed, Flag, Number, Press, Refusal, Text, Upload, Vector

log = logging.getLogger("paraservo_viz.app")

#: Seconds a refusal notification stays on the page.
NOTE_SECONDS = 8.0
#: Seconds a number typed in a box may stay unusable ("1e", "-", "0" on the way to "0.5", "6" on
#: the way to "60" in [40, 170]) before it is refused: each key sends the whole text, so a
#: refusal waits for the typing to stop, and a usable value typed meanwhile cancels it.
TYPING_SECONDS = 1.0
#: Widgets a value is typed into key by key (a slider's and a vector's number boxes too).
TYPED = (
    viser.GuiTextHandle,
    viser.GuiNumberHandle,
    viser.GuiSliderHandle,
    viser.GuiVector2Handle,
    viser.GuiVector3Handle,
)


def _end_upload_progress(api: viser.GuiApi, client_id: int, message: FileTransferStartUpload) -> None:
    """A refused upload's page stops showing it as under way: its button's progress complete (an
    acknowledgement of every byte: the button is usable again) and its "Uploading NAME" toast
    removed (viser's client names it ``upload-`` + the transfer's uuid); it spun for ever, beside
    the refusal, as the parts were never acknowledged."""
    client = api._resolve_client(client_id)
    uuid, size = message.transfer_uuid, message.size_bytes
    if client is None or not isinstance(uuid, str):
        return
    total = size if isinstance(size, int) and not isinstance(size, bool) and size >= 0 else 0
    iface = client.gui._websock_interface
    iface.queue_message(FileTransferPartAck(message.source_component_uuid, uuid, total, total))
    iface.queue_message(RemoveNotificationMessage(uuid=f"upload-{uuid}"))


def number_text(value: float) -> str:
    """A number as a number box shows it (12 significant digits: reads back as the same value
    for every value the app sets)."""
    return f"{float(value):.12g}"


def range_label(name: str, unit: str, lo: float, hi: float, note: str = "") -> str:
    """A number box's label with its unit and range: ``max |v| [m/s] (0-10; 0 = off)``."""
    return f"{name} [{unit}] ({lo:g}-{hi:g}{'; ' + note if note else ''})"


def add_number_box(gui: viser.GuiApi, name: str, unit: str, value: float, lo: float, hi: float, note: str = "") -> Any:
    """A number box that takes what is typed as text (exponent notation: ``1e-1``); bind it with
    ``Number(lo, hi, unit)``: its value is checked and refused like any other number. viser's
    own number box drops the letters of ``1e-1`` (it sends -11) and blanks on ``abc``."""
    hint = f"a number in [{lo:g}, {hi:g}] {unit}; exponent notation (1e-1) accepted"
    handle = gui.add_text(range_label(name, unit, lo, hi, note), initial_value=number_text(value), hint=hint)
    _NUMBER_BOXES[handle._impl.uuid] = Number(lo, hi, unit)
    return handle


#: What each number box accepts (by its uuid): :func:`inferred` gives it to the box.
_NUMBER_BOXES: dict[str, Number] = {}


def control_name(label: str) -> str:
    """A control's name in messages: its label without the units and notes
    (``"gain lambda [1/s]"`` -> ``"gain lambda"``)."""
    return re.split(r" [\[(]", label, maxsplit=1)[0].strip() or label


def label_unit(label: str) -> str:
    """The unit a label gives in brackets (``"noise [px]"`` -> ``"px"``), or ""."""
    m = re.search(r"\[([^\]]*)\]", label)
    return m[1] if m else ""


def inferred(handle: Any) -> Accepts:
    """What a control accepts when the app declared nothing: what its widget offers."""
    if isinstance(handle, viser.GuiButtonHandle):
        return Press()
    if isinstance(handle, viser.GuiUploadButtonHandle):
        return Upload()
    if isinstance(handle, viser.GuiCheckboxHandle):
        return Flag()
    if isinstance(handle, (viser.GuiDropdownHandle, viser.GuiButtonGroupHandle)):
        return Choice(lambda: handle.options)
    if isinstance(handle, (viser.GuiSliderHandle, viser.GuiNumberHandle)):
        return Number(lambda: handle.min, lambda: handle.max, label_unit(handle.label))
    if isinstance(handle, viser.GuiTextHandle):
        return _NUMBER_BOXES.get(handle._impl.uuid) or Text()
    if isinstance(handle, (viser.GuiVector2Handle, viser.GuiVector3Handle)):
        return Vector(len(handle.value), unit=label_unit(handle.label))
    return Fixed("is not set by a page")


@dataclass
class Control:
    """A GUI input, what it accepts, what applies a page's value, and the value in force."""

    handle: Any
    accepts: Accepts
    name: str
    apply: Callable[[Any], None] | None = None
    title: str = "Refused"
    in_force: Any = None
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False)


def _same(a: Any, b: Any) -> bool:
    """Two values of a control equal (tuples of vectors too; NaN never is)."""
    try:
        return bool(a == b)
    except (TypeError, ValueError):
        return False


def _typed(handle: Any, accepts: Accepts) -> Accepts:
    """An integer-valued slider accepts whole numbers only (its value stays an int)."""
    if isinstance(accepts, Number) and isinstance(handle.value, int) and not isinstance(handle.value, bool):
        return replace(accepts, integer=True)
    return accepts


class Controls:
    """The app's controls (see the module docstring).

    ``resync()``: make every control show the session's values (after a refusal); ``applied()``:
    a value was applied (the viewer draws at once); ``refused(line)``: the last refusal's text."""

    def __init__(
        self,
        resync: Callable[[], None] = lambda: None,
        applied: Callable[[], None] = lambda: None,
        refused: Callable[[str], None] = lambda line: None,
    ) -> None:
        self._resync, self._applied, self._refused = resync, applied, refused
        self._controls: dict[str, Control] = {}
        self._notes: dict[tuple[int, str], Any] = {}
        self._notes_lock = threading.Lock()
        self._typing: dict[tuple[int, str], asyncio.TimerHandle] = {}
        #: per (page, control): the value in force when that page began typing, and its last key's time
        self._bursts: dict[tuple[int, str], tuple[Any, float]] = {}
        #: seconds before a text box's unusable text is refused (0: at once, e.g. in tests)
        self.typing_seconds = TYPING_SECONDS

    # ---- declaring --------------------------------------------------------------------------
    def bind(
        self,
        handle: Any,
        accepts: Accepts | None = None,
        apply: Callable[[Any], None] | None = None,
        *,
        name: str | None = None,
        title: str = "Refused",
    ) -> Any:
        """Declare what ``handle`` accepts (default: :func:`inferred`) and, with ``apply(event)``,
        apply each page's checked value (``event.target.value``); returns ``handle``."""
        accepts = _typed(handle, accepts if accepts is not None else inferred(handle))
        label = getattr(handle, "label", None) or ""
        control = Control(handle, accepts, name or control_name(label), apply, title, handle.value)
        self._controls[handle._impl.uuid] = control
        if apply is not None:
            handle.on_update(lambda event: self._updated(control, event))
        return handle

    def unbind(self, handle: Any) -> None:
        """Forget a control whose page left (a page's own controls: see :mod:`.page_display`)."""
        self._controls.pop(handle._impl.uuid, None)

    def control(self, handle: Any) -> Control:
        """The control of a handle (declared, or inferred from its widget)."""
        c = self._controls.get(handle._impl.uuid)
        if c is None or c.handle is not handle:
            label = getattr(handle, "label", None) or type(handle).__name__
            c = Control(handle, _typed(handle, inferred(handle)), control_name(label), in_force=handle.value)
        return c

    # ---- layer 1: in front of viser's handler ---------------------------------------------
    def install(self, api: viser.GuiApi) -> None:
        """Check every update a page sends to ``api`` (the server's GUI or a page's own) before
        viser stores it; the guard replaces viser's handler for ``GuiUpdateMessage``."""
        original = api._handle_gui_updates
        if getattr(original, "_paraservo_guard", False):
            return

        async def guarded(client_id: int, message: GuiUpdateMessage) -> None:
            try:
                await self._checked(api, original, client_id, message)
            except Exception:  # never an unretrieved task exception
                log.exception("GUI update failed")

        guarded._paraservo_guard = True  # type: ignore[attr-defined]
        iface = api._websock_interface
        iface.unregister_handler(GuiUpdateMessage, original)
        iface.register_handler(GuiUpdateMessage, guarded)
        api._handle_gui_updates = guarded  # type: ignore[method-assign]
        self._install_uploads(api)

    def _install_uploads(self, api: viser.GuiApi) -> None:
        """Uploads: a transfer larger than its button accepts is refused before any byte is kept,
        and one whose parts outgrow its declared size is dropped (viser keeps every part)."""
        start, part = api._handle_file_transfer_start, api._handle_file_transfer_part
        states = api._current_file_upload_states

        def start_checked(client_id: int, message: FileTransferStartUpload) -> None:
            handle = api._gui_input_handle_from_uuid.get(message.source_component_uuid, None)
            accepts = self.control(handle).accepts if handle is not None else None
            if isinstance(accepts, Upload):
                try:
                    accepts.check_size(message.size_bytes, message.part_count)
                except Refusal as r:
                    self._refuse_update(api, client_id, self.control(handle), r.why)
                    _end_upload_progress(api, client_id, message)
                    return
            start(client_id, message)

        def part_checked(client_id: int, message: FileTransferPart) -> None:
            state = states.get(message.transfer_uuid)
            content = message.content
            if state is not None and (
                not isinstance(content, bytes) or state["transferred_bytes"] + len(content) > state["total_bytes"]
            ):
                states.pop(message.transfer_uuid, None)  # not bytes, or lies about its size: nothing kept
                return
            part(client_id, message)

        iface = api._websock_interface
        for cls, old, new in ((FileTransferStartUpload, start, start_checked), (FileTransferPart, part, part_checked)):
            iface.unregister_handler(cls, old)
            iface.register_handler(cls, new)

    async def _checked(self, api: viser.GuiApi, original: Any, client_id: int, message: Any) -> None:
        handle = api._gui_input_handle_from_uuid.get(getattr(message, "uuid", None), None)
        if handle is None or handle._impl.removed:
            return
        control = self.control(handle)
        key = (client_id, handle._impl.uuid)
        typing = self._typing.pop(key, None)
        if typing is not None:  # a newer text from that page: the refusal waiting for it is moot
            typing.cancel()
        if isinstance(handle, TYPED):
            now = asyncio.get_running_loop().time()
            start, last = self._bursts.get(key, (None, -float("inf")))
            self._bursts[key] = (handle.value if now - last > self.typing_seconds else start, now)
        updates = getattr(message, "updates", None)
        if not isinstance(updates, dict) or list(updates) != ["value"]:
            keys = f"{len(updates)} properties" if isinstance(updates, dict) else "no properties"
            self._refuse_update(api, client_id, control, f"a page may change only its value, got {keys}")
            return
        try:
            value = control.accepts.check(updates["value"])
        except Refusal as r:
            self._refuse_update(api, client_id, control, r.why)
            return
        await original(client_id, GuiUpdateMessage(message.uuid, {"value": value}))

    def _refuse_update(self, api: viser.GuiApi, client_id: int, control: Control, why: str, now: bool = False) -> None:
        """Refused before viser stored it: the page that sent it shows the value in force again
        (a text box: once the typing stopped for :attr:`typing_seconds`)."""
        handle = control.handle
        if isinstance(handle, TYPED) and self.typing_seconds > 0 and not now:
            key = (client_id, handle._impl.uuid)
            self._typing[key] = asyncio.get_running_loop().call_later(
                self.typing_seconds, self._typing_stopped, api, client_id, control, why
            )  # fmt: skip
            return
        if not (handle._impl.is_button or isinstance(handle, viser.GuiUploadButtonHandle)):  # no value shown
            api._websock_interface.queue_message(GuiUpdateMessage(handle._impl.uuid, {"value": handle.value}))
        self._tell(api._resolve_client(client_id), control, control.title, f"{control.name}: {why}")

    def _typing_stopped(self, api: viser.GuiApi, client_id: int, control: Control, why: str) -> None:
        """The page stopped typing on a refused value: refused after all. A usable value it typed on
        the way ("1" of "15") was applied meanwhile: the value in force before the typing is
        applied again (in viser's thread pool, as a page's update is), so a refusal leaves the
        session as it was, not at a value the user never chose."""
        key = (client_id, control.handle._impl.uuid)
        self._typing.pop(key, None)
        start = self._bursts.pop(key, (None, 0.0))[0]
        handle = control.handle
        if control.apply is None or start is None or _same(handle.value, start):
            self._refuse_update(api, client_id, control, why, now=True)
            return

        def restore() -> None:
            client = api._resolve_client(client_id)
            try:
                handle.value = start  # every page shows it; the callback records it in force
                if client is not None:
                    self._updated(control, viser.GuiEvent(client_id=client_id, client=client, target=handle))
            finally:
                self._refuse_update(api, client_id, control, why, now=True)

        api._thread_executor.submit(restore)

    # ---- layer 2: the callback ----------------------------------------------------------------
    def _updated(self, control: Control, event: Any) -> None:
        handle = control.handle
        if getattr(event, "client", None) is None:  # set by the server itself (sync, restore)
            control.in_force = handle.value
            return
        with control.lock:
            try:
                control.accepts.check(handle.value)
            except Refusal as r:
                self.refuse(control, event.client, f"{control.name}: {r.why}")
                return
            try:
                assert control.apply is not None
                control.apply(event)
            except ParaservoError as exc:
                self.refuse(control, event.client, str(exc))
                return
            except Exception as exc:
                log.exception("control %s failed", control.name)
                line = f"{type(exc).__name__}: {exc} (details in the log)"
                self.refuse(control, event.client, line, "Internal error")
                return
            control.in_force = handle.value
        self._applied()

    def refuse(self, control: Control, client: Any, line: str, title: str | None = None) -> None:
        """Set the control back to the value in force for every page, the session's controls to
        the session's values, and tell ``client`` why (one notification)."""
        handle = control.handle
        try:
            if handle.value != control.in_force:
                handle.value = control.in_force
            self._resync()
        finally:
            self._tell(client, control, title or control.title, line)

    def forget(self, client: Any) -> None:
        """A page left: drop its notification handles and what it was typing."""
        cid = getattr(client, "client_id", id(client))
        with self._notes_lock:
            for key in [k for k in self._notes if k[0] == cid]:
                del self._notes[key]
        for key in [k for k in list(self._bursts) if k[0] == cid]:
            self._bursts.pop(key, None)

    def _tell(self, client: Any, control: Control, title: str, line: str) -> None:
        self._refused(line)
        log.info("refused: %s", line)
        if client is None:
            return
        key = (getattr(client, "client_id", id(client)), control.handle._impl.uuid)
        with self._notes_lock:
            old = self._notes.pop(key, None)
            try:
                if old is not None and not old._impl.removed:
                    old.remove()
                self._notes[key] = client.add_notification(title, line, auto_close_seconds=NOTE_SECONDS, color="red")
            except Exception:  # a page that just left
                log.debug("notification to a gone page", exc_info=True)
