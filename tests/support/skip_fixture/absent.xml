<?xml version="1.0" encoding="UTF-8"?>
<!-- scripts/check-skips fixture: one test skipped for data that is not in this folder, one passed. -->
<testsuite name="fixture" tests="2" failures="0" disabled="0" skipped="1">
	<testcase name="suite: needs a file that is absent" classname="x" time="0" status="notrun">
		<skipped message="SKIP_RETURN_CODE=77"/>
		<system-out>[doctest] doctest version is "2.4.9"
x.cc:10: MESSAGE: SKIPPED (needs data:no_such_file.csv): ../shared/data/no_such_file.csv is not on this machine
</system-out>
	</testcase>
	<testcase name="suite: runs" classname="y" time="0" status="run">
		<system-out>ok
</system-out>
	</testcase>
</testsuite>
