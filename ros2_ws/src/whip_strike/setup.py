from glob import glob

from setuptools import find_packages, setup

package_name = 'whip_strike'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/atlas', glob('atlas/*.npz')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Whip project maintainers',
    maintainer_email='maintainers@whip-project.org',
    description=(
        'A strike at any target, no ROS: the atlas, the planner, the identification '
        'of the whip, the strike loop and its log, the in-process simulator and plant.'
    ),
    license='Apache-2.0',
)
