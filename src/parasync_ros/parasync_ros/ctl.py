# Copyright 2026 ParaSync developers
# SPDX-License-Identifier: Apache-2.0
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""``parasync-ctl``: operate a running cabinet without the ros2 CLI (what ``ros2 service call``, ``ros2 param`` and
``ros2 topic echo /diagnostics`` would do).

    parasync-ctl (--domain N | --bag BAG) [--namespace /NS] COMMAND ...
      estop | enable             the plant's e-stop / re-enable (std_srvs/Trigger ``plant/estop``, ``plant/enable``)
      fault NAME                 start a configured fault (``plant/fault/NAME``)
      get NODE KEY               a parameter's value (``NODE/get_parameters``)
      set NODE KEY=VALUE         change a parameter (YAML value; the node refuses what its declaration refuses)
      status                     the last /diagnostics of the plant: servo loop, amplifiers, errors, faults

The run is found by its DDS domain, or by its bag: ``scripts/run_experiment.sh`` holds the lock
``<dir>/.<name>.lock/pid`` beside the bag and the domain claim ``/tmp/parasync-domain-<id>/pid`` (``ros_env.sh``)
with the same pid. ``--namespace`` reaches the cabinet started under it (``run_experiment.sh --namespace``):
the operator's node lives there, so the relative names above resolve below it. Discovery stays on this machine.
Exit status: 0 done, 1 refused by the node or no answer, 2 bad usage or no such run.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import yaml

from parasync_core import bagpaths, topics

TIMEOUT = 20.0      # s of wall time to discover a service or receive /diagnostics


class Refused(Exception):
    """The node said no, or did not answer: exit status 1."""


def domain_of_bag(bag: str, claims: Path | None = None) -> int:
    """The domain id of the live run writing ``bag`` (a ValueError naming the bag if there is none)."""
    bag_path = bagpaths.folder(Path(bag).absolute())      # the folder, its .mcap file or <name>.mcap
    name = bag_path.name
    try:
        pid = (bag_path.parent / f'.{name}.lock' / 'pid').read_text().strip()
    except OSError:
        raise ValueError(f'--bag {bag_path}: no run is writing it (no lock .{name}.lock beside it)') from None
    root = claims or Path(os.environ.get('PARASYNC_DOMAIN_ROOT', '/tmp'))
    for claim in sorted(root.glob('parasync-domain-*')):
        try:
            if (claim / 'pid').read_text().strip() == pid:
                return int(claim.name.rsplit('-', 1)[1])
        except (OSError, ValueError):
            continue
    raise ValueError(f'--bag {bag_path}: its run (pid {pid}) holds no domain claim under {root}')


class Operator:
    """A client of a running graph: an rclpy context of its own on the run's domain, confined to this machine."""

    def __init__(self, domain: int, name: str = 'parasync_ctl', timeout: float = TIMEOUT,
                 namespace: str = '') -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.ctx, namespace=namespace or None)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self.clients: dict = {}
        self.timeout = timeout          # wall s to discover a service or receive /diagnostics

    def call(self, srv_type, name: str, request):
        """The response of service ``name`` (asked again while discovery completes; :class:`Refused` if none)."""
        timeout = self.timeout
        if name not in self.clients:
            self.clients[name] = self.node.create_client(srv_type, name)
        cli = self.clients[name]
        if not cli.wait_for_service(timeout_sec=timeout):
            raise Refused(f'{self.node.resolve_service_name(name)}: no such service on domain '
                          f'{self.ctx.get_domain_id()} within {timeout:g} s')
        for _ in range(4):      # a fresh client's first response can be lost while discovery completes
            fut = cli.call_async(request)
            self.executor.spin_until_future_complete(fut, timeout_sec=5)
            if fut.result() is not None:
                return fut.result()
        raise Refused(f'{name}: no response')

    def trigger(self, name: str) -> str:
        """Call a std_srvs/Trigger service; its message, or :class:`Refused` with it."""
        from std_srvs.srv import Trigger
        res = self.call(Trigger, name, Trigger.Request())
        if not res.success:
            raise Refused(f'{name}: {res.message}')
        return res.message or 'ok'

    def get(self, node: str, key: str):
        """A parameter's value (:class:`Refused` if the node has no such parameter)."""
        from rcl_interfaces.msg import ParameterType
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python
        value = self.call(GetParameters, f'{node}/get_parameters', GetParameters.Request(names=[key])).values[0]
        if value.type == ParameterType.PARAMETER_NOT_SET:
            raise Refused(f'{node}: no parameter {key}')
        return parameter_value_to_python(value)

    def set(self, node: str, key: str, value) -> None:
        """Set a parameter; :class:`Refused` with the node's reason if it refuses."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        req = SetParameters.Request(parameters=[Parameter(key, value=value).to_parameter_msg()])
        result = self.call(SetParameters, f'{node}/set_parameters', req).results[0]
        if not result.successful:
            raise Refused(f'{node}: {key} refused: {result.reason}')

    def diagnostics(self) -> list:
        """The statuses of the next /diagnostics message (:class:`Refused` if none arrives in time)."""
        timeout = self.timeout
        from diagnostic_msgs.msg import DiagnosticArray
        from .qos import profile
        got: list = []
        sub = self.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, got.append,
                                            profile(topics.DIAGNOSTICS))
        end = time.monotonic() + timeout
        while not got and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.1)
        self.node.destroy_subscription(sub)
        if not got:
            raise Refused(f'no {self.node.resolve_topic_name(topics.DIAGNOSTICS)} within {timeout:g} s on domain '
                          f'{self.ctx.get_domain_id()}')
        return got[-1].status

    def close(self) -> None:
        import rclpy
        rclpy.try_shutdown(context=self.ctx)


LEVELS = ('OK', 'WARN', 'ERROR', 'STALE')     # diagnostic_msgs/DiagnosticStatus levels 0–3


def status_lines(statuses) -> list[str]:
    """Per diagnostic status: ``name [LEVEL] message``, then its ``key=value`` pairs indented."""
    out = []
    for s in statuses:
        level = s.level[0] if isinstance(s.level, (bytes, bytearray)) else int(s.level)
        out.append(f'{s.name} [{LEVELS[level] if level < len(LEVELS) else level}] {s.message}')
        out += [f'  {kv.key}={kv.value}' for kv in s.values]
    return out


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='parasync-ctl', description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    where = ap.add_mutually_exclusive_group(required=True)
    where.add_argument('--domain', type=int, help='the run\'s ROS_DOMAIN_ID')
    where.add_argument('--bag', help='the bag the run is writing (its domain is looked up)')
    ap.add_argument('--namespace', default='', help="the cabinet's namespace (run_experiment.sh --namespace)")
    ap.add_argument('--timeout', type=float, default=TIMEOUT, help='wall s to wait for the cabinet')
    cmd = ap.add_subparsers(dest='command', required=True)
    cmd.add_parser('estop', help='e-stop the plant (amplifiers off, brakes)')
    cmd.add_parser('enable', help='re-enable the amplifiers')
    cmd.add_parser('fault', help='start a configured fault').add_argument('name')
    get = cmd.add_parser('get', help='print a parameter')
    get.add_argument('node')
    get.add_argument('key')
    put = cmd.add_parser('set', help='set a parameter (KEY=VALUE, VALUE in YAML)')
    put.add_argument('node')
    put.add_argument('assignment', metavar='KEY=VALUE')
    cmd.add_parser('status', help='print the plant\'s last /diagnostics')
    return ap


def run(op: Operator, args) -> str:
    """Carry out one command; what to print."""
    if args.command in ('estop', 'enable'):
        return op.trigger(f'plant/{args.command}')
    if args.command == 'fault':
        return op.trigger(f'plant/fault/{args.name}')
    if args.command == 'get':
        return yaml.safe_dump(op.get(args.node, args.key), default_flow_style=True).removesuffix('...\n').strip()
    if args.command == 'set':
        key, value = args.assignment.split('=', 1)
        op.set(args.node, key, yaml.safe_load(value))
        return f'{args.node}: {key} = {value}'
    return '\n'.join(status_lines(op.diagnostics()))


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.command == 'set' and '=' not in args.assignment:
        print(f'parasync-ctl: set {args.node} {args.assignment}: expected KEY=VALUE', file=sys.stderr)
        return 2
    try:
        namespace = topics.check_namespace(args.namespace)
        domain = args.domain if args.bag is None else domain_of_bag(args.bag)
    except ValueError as exc:
        print(f'parasync-ctl: {exc}', file=sys.stderr)
        return 2
    op = Operator(domain, timeout=args.timeout, namespace=namespace)
    try:
        print(run(op, args))
        return 0
    except Refused as exc:
        print(f'parasync-ctl: {exc}', file=sys.stderr)
        return 1
    finally:
        op.close()


if __name__ == '__main__':
    sys.exit(main())
