"""The PDF's external links (make pdf), checked as the weekly link check
checks the book's: every URL poppler's ``pdfinfo -url`` lists is asked for
once; the broken ones are printed, and the exit status is 1 if there are any.

Run by .github/workflows/linkcheck.yml after `make pdf`; never by CI.
"""
import subprocess
import sys
import urllib.error
import urllib.request

PDF = "_build/pdf/dq8-course.pdf"


def urls(pdf=PDF):
    lines = subprocess.run(["pdfinfo", "-url", pdf], capture_output=True, text=True,
                           check=True).stdout.splitlines()[1:]
    return sorted({line.split()[-1] for line in lines if line.split()[-1].startswith("http")})


def status(url):
    request = urllib.request.Request(url, method="HEAD",
                                     headers={"User-Agent": "dq8-course link check"})
    try:
        with urllib.request.urlopen(request, timeout=30) as response:
            return response.status
    except urllib.error.HTTPError as error:
        return error.code
    except (urllib.error.URLError, TimeoutError) as error:
        return f"no answer ({error})"


def main():
    broken = [(url, code) for url in urls() if (code := status(url)) not in (200, 301, 302)]
    for url, code in broken:
        print(f"broken: {url}: {code}")
    print(f"{len(broken)} broken of the PDF's external links")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
