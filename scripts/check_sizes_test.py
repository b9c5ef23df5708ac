#!/usr/bin/env python3
"""Tests of scripts/check_sizes.py's function finder (ctest: code.sizes_checker)."""
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import check_sizes  # noqa: E402


def body(n):
    """A function whose definition spans n lines."""
    return 'int f() {\n' + '  x();\n' * (n - 2) + '}\n'


class FunctionFinder(unittest.TestCase):
    def test_counts_signature_to_closing_brace(self):
        fs = check_sizes.functions('namespace a {\n' + body(81) + '}\n')
        self.assertEqual([(f[0], f[3]) for f in fs], [('f', 81)])

    def test_braces_in_comments_and_strings_do_not_count(self):
        src = 'void g() {\n  // }\n  const char* s = "}{";\n  /* { */\n  char c = \'}\';\n}\n'
        self.assertEqual([f[3] for f in check_sizes.functions(src)], [6])

    def test_members_lambdas_and_classes(self):
        src = ('struct S {\n  int m() const {\n    return 1;\n  }\n};\n'
               'void h() {\n  auto l = [] {\n    return 2;\n  };\n}\n'
               'const int table[] = {1, 2, 3};\n')
        got = [(f[0], f[3]) for f in check_sizes.functions(src)]
        self.assertEqual(got, [('m', 3), ('h', 5)])


if __name__ == '__main__':
    unittest.main()
