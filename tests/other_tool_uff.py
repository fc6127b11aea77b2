"""Dataset-58 time records written by pyuff directly: the "different tool" of the spin-test tests.

``identify`` must read files it did not write; these tests build them with pyuff's own
``prepare_58``, which wants every header field, also for time records.
"""

from __future__ import annotations

import numpy as np

#: The unit exponents and unused data types of a dataset 58 header, all zero.
ZERO_HEADER_FIELDS = dict.fromkeys(
    ["abscissa_len_unit_exp", "abscissa_force_unit_exp", "abscissa_temp_unit_exp", "ordinate_len_unit_exp",
     "ordinate_force_unit_exp", "ordinate_temp_unit_exp", "orddenom_spec_data_type", "orddenom_len_unit_exp",
     "orddenom_force_unit_exp", "orddenom_temp_unit_exp", "z_axis_spec_data_type", "z_axis_len_unit_exp",
     "z_axis_force_unit_exp", "z_axis_temp_unit_exp"], 0)


def time_record_set(name, node, direction, ordinate_type, x, dt, data, load_case, *, binary=False) -> dict:
    """A pyuff set of one time record (function type 1) on the even abscissa ``x`` with step ``dt``."""
    import pyuff

    x = np.asarray(x, dtype=float)
    return pyuff.prepare_58(
        func_type=1, id1=name, rsp_node=node, rsp_dir=direction, ref_node=0, ref_dir=0, binary=int(binary),
        data=np.asarray(data, dtype=float), abscissa_spacing=1, abscissa_min=float(x[0]), abscissa_inc=float(dt),
        x=x, num_pts=len(data), ord_data_type=4, load_case_id=load_case, ver_num=0,
        ordinate_spec_data_type=ordinate_type, abscissa_spec_data_type=17, abscissa_axis_units_lab="s",
        ordinate_axis_units_lab="", orddenom_axis_units_lab="", z_axis_axis_units_lab="", z_axis_value=0.0,
        **ZERO_HEADER_FIELDS)
