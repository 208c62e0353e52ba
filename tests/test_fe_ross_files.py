"""`FERotor.from_ross` of a ROSS rotor file: a file that is not one (not TOML, no
`[parameters]` table, no such file) is refused naming the file and what it lacks, before
ROSS is imported (these tests run without ROSS); what ROSS's reader refuses in a file that
passes those checks is a `ValueError` naming the file (with ROSS only). The command line's
`--rotor FILE.toml` says the same in one line, exit 2."""

import sys

import pytest
from test_cli_fe import _base, _one_line_exit_2

import rotorjax as rj

RUB = dict(rub_node=2, delta=1e-4, kc=1e7, mu=0.1)
ELEMENT = '["ShaftElement_0"]\nL = 0.25\nidl = 0.0\nodl = 0.05\nn = 0\n'


@pytest.fixture
def without_ross(monkeypatch):
    monkeypatch.setitem(sys.modules, "ross", None)  # `import ross` fails, as without the extra


@pytest.mark.parametrize(
    "text, words",
    [
        (ELEMENT, ["lacks the table [parameters]", "'ShaftElement_0'"]),
        ('ross_version = "2.3.0"\n', ["lacks the table [parameters]", "tables are none"]),
        ("[parameters\nL = ", ["not TOML"]),
    ],
    ids=["elements without parameters", "no tables", "not TOML"],
)
def test_a_file_that_is_not_a_ross_rotor_is_named(tmp_path, without_ross, text, words):
    path = tmp_path / "rotor.toml"
    path.write_text(text)
    with pytest.raises(ValueError) as error:
        rj.FERotor.from_ross(path, **RUB)
    message = str(error.value)
    assert str(path) in message and all(w in message for w in words), message


def test_a_missing_ross_file_is_named(tmp_path, without_ross):
    path = tmp_path / "absent.toml"
    with pytest.raises(FileNotFoundError, match="absent.toml"):
        rj.FERotor.from_ross(str(path), **RUB)


def test_the_command_line_names_the_file_and_the_missing_table(tmp_path, capsys, without_ross):
    path = tmp_path / "rotor.toml"
    path.write_text(ELEMENT)
    words = ("--rotor", str(path), "[parameters]")
    _one_line_exit_2(_base(path), capsys, tmp_path / "out", *words)


@pytest.mark.parametrize(
    "table, words",
    [
        (ELEMENT, "an element lacks the entry"),  # a shaft element without most of its entries
        ('["Rubbish_0"]\nL = 0.25\n', "the element type 'Rubbish'"),
    ],
    ids=["an element's entry missing", "an unknown element"],
)
def test_what_ross_refuses_is_a_value_error_naming_the_file(tmp_path, table, words):
    pytest.importorskip("ross")
    path = tmp_path / "rotor.toml"
    path.write_text("[parameters]\n" + table)
    with pytest.raises(ValueError, match="ROSS cannot build the rotor") as error:
        rj.FERotor.from_ross(path, **RUB)
    assert str(path) in str(error.value) and words in str(error.value), str(error.value)
