"""A dictionary file in OpenCV's own YAML format: artuga prints it, OpenCV reads it back.

The file is OpenCV's ArUco tutorial dictionary (opencv_contrib_aruco/tutorial_dict.yml in the real
data, 35 codes of 6x6). OpenCV loads it with cv2.FileStorage + Dictionary.readDictionary,
independently of artuga's parser.
"""

from conftest import (TUTORIAL_DICT, artuga_json, detect, make_marker, need_realdata, opencv_code,
                      peer_module, rasterise_pdf, rasterise_svg, read_gray)

need_realdata(TUTORIAL_DICT)

cv2 = peer_module("cv2")
np = peer_module("numpy")

MARKER_ID = 3


def opencv_tutorial_dictionary():
    """The tutorial dictionary as OpenCV itself reads the YAML file."""
    storage = cv2.FileStorage(str(TUTORIAL_DICT), cv2.FILE_STORAGE_READ)
    assert storage.isOpened(), f"OpenCV cannot open {TUTORIAL_DICT}"
    dictionary = cv2.aruco.Dictionary()
    assert dictionary.readDictionary(storage.root()), "OpenCV readDictionary failed"
    storage.release()
    assert (dictionary.markerSize, dictionary.bytesList.shape[0]) == (6, 35)
    return dictionary


def test_yaml_dictionary_codes_match_opencv():
    """`dict show FILE.yml --json` gives the same 35 codes of 6x6 as OpenCV's reading of it."""
    reference = opencv_tutorial_dictionary()
    ours = artuga_json("dict", "show", TUTORIAL_DICT, "--json")
    assert ours["bits"] == 6
    expected = ["".join(str(int(b)) for b in opencv_code(reference, i).ravel()) for i in range(35)]
    assert ours["codes"] == expected


def test_yaml_dictionary_marker_detects_in_png_pdf_svg(tmp_path):
    """`make marker --dict tutorial_dict.yml --id 3`: OpenCV, using the dictionary it loaded
    from the same YAML, finds exactly id 3 in our PNG, in pdftoppm's raster of our PDF and in
    rsvg-convert's raster of our SVG."""
    reference = opencv_tutorial_dictionary()
    files = make_marker(tmp_path / "m", str(TUTORIAL_DICT), MARKER_ID, size="50mm")
    rasters = {
        "png": files["png"],
        "pdf": rasterise_pdf(files["pdf"], 300, tmp_path / "pdf")[0],
        "svg": rasterise_svg(files["svg"], 300, tmp_path / "svg.png"),
    }
    for fmt, raster in rasters.items():
        ids, _ = detect(reference, read_gray(raster))
        assert ids == [MARKER_ID], f"{fmt}: OpenCV found {ids}"
